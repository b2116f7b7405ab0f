//! The optional `[control]` table. Only `upright` is required; every other key has a default
//! or comes from the command line:
//!
//! ```toml
//! [control]
//! upright = [0.0, 1.5707963267948966]      # [q1.., q2]: the equilibrium to catch
//! energy_target = "m * g * l"              # default F(upright)
//! energy_target_differs = "why"            # only when energy_target is not F(upright)
//! initial_state = [0, -1.5, 0, 0]          # [q1.., q2, q1dot.., q2dot]
//! kp = [70.0]                              # kp, kd, kc, ke: all four or none
//! kd = [2.8]
//! kc = [1.2]
//! ke = 2.2
//! switch_energy = 0.02                     # the scale-free switching rule's tolerances
//! switch_angle = 0.05
//! switch_q1 = 0.05
//! lqr_q = [1, 1, 1, 1]                     # LQR weights (diagonals): 2 (n + 1) and n entries
//! lqr_r = [2]
//! torque_limit = 11.0                      # N m (or N), for the catch's default weights
//! equilibrium_tolerance = 1e-9             # |dF/dq| at the upright, relative to its scale
//! swing_law = "spong"                      # the plain runs' swing law: "level-set" (default) or "spong"
//! spong = { kp = [20.0], kd = [5.0], ke = [-10.0], sat = 100.0 }   # its gains (default: the command line's); sat optional
//! ```

use super::{span, Allow, Cx, Decl, Numbers, Result, TStr};
use crate::desc::{Control, ControlGains, ErrorKind, Spanned, SpongDesc, SwingLawName};
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawControl {
    upright: Option<Numbers>,
    energy_target: Option<TStr>,
    energy_target_differs: Option<TStr>,
    initial_state: Option<Numbers>,
    kp: Option<Numbers>,
    kd: Option<Numbers>,
    kc: Option<Numbers>,
    ke: Option<toml::Spanned<f64>>,
    switch_energy: Option<toml::Spanned<f64>>,
    switch_angle: Option<toml::Spanned<f64>>,
    switch_q1: Option<toml::Spanned<f64>>,
    lqr_q: Option<Numbers>,
    lqr_r: Option<Numbers>,
    torque_limit: Option<toml::Spanned<f64>>,
    equilibrium_tolerance: Option<toml::Spanned<f64>>,
    swing_law: Option<TStr>,
    spong: Option<toml::Spanned<RawSpong>>,
}

/// `spong = { kp = [..], kd = [..], ke = [..], sat = .. }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpong {
    kp: Option<Numbers>,
    kd: Option<Numbers>,
    ke: Option<Numbers>,
    sat: Option<toml::Spanned<f64>>,
}

impl Cx<'_> {
    /// The `[control]` table of a system with `n` active coordinates: sizes, finiteness,
    /// positivity, and the gains given all together or not at all.
    pub(super) fn control(
        &self,
        raw: toml::Spanned<RawControl>,
        n: usize,
        names: &[Decl],
    ) -> Result<Control> {
        let at = span(raw.span());
        let c = raw.into_inner();
        let upright = self.require(c.upright, at, "upright", "[control]")?;
        let upright = self.numbers(
            &upright,
            "upright",
            n + 1,
            "give `[q1.., q2]`: every coordinate, active then passive",
        )?;
        let energy_target = c
            .energy_target
            .map(|e| self.expr(&e, names, Allow::Constants("`energy_target`")))
            .transpose()?;
        if let (None, Some(why)) = (&energy_target, &c.energy_target_differs) {
            return Err(self.err(
                ErrorKind::InvalidValue,
                span(why.span()),
                "`energy_target_differs` without an `energy_target`",
                "give `energy_target = \"...\"`, or remove the key (Edes then is F(upright))",
            ));
        }
        let optional = |v: Option<Numbers>, key: &str, len: usize, hint: &str| {
            v.map(|v| self.numbers(&v, key, len, hint)).transpose()
        };
        let initial_state = optional(
            c.initial_state,
            "initial_state",
            2 * (n + 1),
            "give `[q1.., q2, q1dot.., q2dot]`: positions then velocities",
        )?;
        let gains = self.control_gains(at, n, c.kp, c.kd, c.kc, c.ke)?;
        let positive = |v: Option<toml::Spanned<f64>>, key: &str| -> Result<Option<Spanned<f64>>> {
            let Some(v) = v else { return Ok(None) };
            let v = self.finite(&v)?;
            if v.value <= 0.0 {
                return Err(self.err(
                    ErrorKind::InvalidValue,
                    v.span,
                    format!("`{key}` must be positive, got {}", v.value),
                    "give a positive number",
                ));
            }
            Ok(Some(v))
        };
        let lqr_q = optional(
            c.lqr_q,
            "lqr_q",
            2 * (n + 1),
            "one weight per state component: q1.., q2, q1dot.., q2dot",
        )?;
        let lqr_r = optional(c.lqr_r, "lqr_r", n, "one weight per active coordinate")?;
        for (w, key) in [(&lqr_q, "lqr_q"), (&lqr_r, "lqr_r")] {
            if let Some(w) = w {
                self.all_positive(
                    w,
                    key,
                    "LQR weights are the diagonals of Q and R: give positive numbers",
                )?;
            }
        }
        let spong = c.spong.map(|t| self.spong(t, n)).transpose()?;
        let swing_law = match c.swing_law {
            None => None,
            Some(l) => {
                let at = span(l.span());
                let value = match l.get_ref().as_str() {
                    "level-set" => SwingLawName::LevelSet,
                    "spong" => SwingLawName::Spong,
                    other => {
                        return Err(self.err(
                            ErrorKind::InvalidValue,
                            at,
                            format!("unknown swing law `{}`", other.escape_debug()),
                            "give \"level-set\" (the paper's law, the default) or \"spong\"",
                        ))
                    }
                };
                Some(Spanned { value, span: at })
            }
        };
        Ok(Control {
            upright,
            energy_target,
            energy_target_differs: c.energy_target_differs.map(|w| Spanned {
                value: w.get_ref().clone(),
                span: span(w.span()),
            }),
            initial_state,
            gains,
            switch_energy: positive(c.switch_energy, "switch_energy")?,
            switch_angle: positive(c.switch_angle, "switch_angle")?,
            switch_q1: positive(c.switch_q1, "switch_q1")?,
            lqr_q,
            lqr_r,
            torque_limit: positive(c.torque_limit, "torque_limit")?,
            equilibrium_tolerance: positive(c.equilibrium_tolerance, "equilibrium_tolerance")?,
            swing_law,
            spong,
            span: self.header(at),
        })
    }

    fn control_gains(
        &self,
        at: crate::desc::Span,
        n: usize,
        kp: Option<Numbers>,
        kd: Option<Numbers>,
        kc: Option<Numbers>,
        ke: Option<toml::Spanned<f64>>,
    ) -> Result<Option<ControlGains>> {
        let given = [kp.is_some(), kd.is_some(), kc.is_some(), ke.is_some()];
        if given.iter().all(|g| !g) {
            return Ok(None);
        }
        if let Some(missing) = given
            .iter()
            .zip(["kp", "kd", "kc", "ke"])
            .find(|(g, _)| !**g)
            .map(|(_, k)| k)
        {
            return Err(self.err(
                ErrorKind::MissingBlock,
                self.header(at),
                format!("[control] gives some gains but not `{missing}`"),
                "give all four of kp, kd, kc and ke, or none (then pass --gains, or run `underactuated tune`)",
            ));
        }
        let vector = |v: Option<Numbers>, key: &str| -> Result<Spanned<Vec<f64>>> {
            let v = self.require(v, at, key, "[control]")?;
            let v = self.numbers(&v, key, n, "one gain per active coordinate")?;
            self.all_positive(&v, key, "Theorem 2 needs positive definite gain matrices")?;
            self.in_gain_range(&v, key)?;
            Ok(v)
        };
        let ke = self.finite(&self.require(ke, at, "ke", "[control]")?)?;
        if ke.value <= 0.0 {
            return Err(self.err(
                ErrorKind::InvalidValue,
                ke.span,
                format!("`ke` must be positive, got {}", ke.value),
                "Theorem 2 needs ke > 0",
            ));
        }
        self.in_gain_range(
            &Spanned {
                value: vec![ke.value],
                span: ke.span,
            },
            "ke",
        )?;
        Ok(Some(ControlGains {
            kp: vector(kp, "kp")?,
            kd: vector(kd, "kd")?,
            kc: vector(kc, "kc")?,
            ke,
        }))
    }

    /// Spong's gains: `kp`, `kd` positive, `ke` finite and not zero (signed), one per active
    /// coordinate each; `sat` positive when given.
    fn spong(&self, raw: toml::Spanned<RawSpong>, n: usize) -> Result<SpongDesc> {
        let at = span(raw.span());
        let r = raw.into_inner();
        let table = "[control] spong";
        let vector = |v: Option<Numbers>, key: &str| -> Result<Spanned<Vec<f64>>> {
            let v = self.require(v, at, key, table)?;
            self.numbers(&v, key, n, "one gain per active coordinate")
        };
        let (kp, kd, ke) = (
            vector(r.kp, "kp")?,
            vector(r.kd, "kd")?,
            vector(r.ke, "ke")?,
        );
        for (v, key) in [(&kp, "kp"), (&kd, "kd")] {
            self.all_positive(
                v,
                key,
                "the servo's stiffness and damping: give positive numbers",
            )?;
        }
        if ke.value.contains(&0.0) {
            return Err(self.err(
                ErrorKind::InvalidValue,
                ke.span,
                "`ke` has a zero entry: that joint would not pump",
                "give a non-zero gain (negative pumps an acrobot, Spong 1996's sign)",
            ));
        }
        let sat = match r.sat {
            None => None,
            Some(v) => {
                let v = self.finite(&v)?;
                if v.value <= 0.0 {
                    return Err(self.err(
                        ErrorKind::InvalidValue,
                        v.span,
                        format!("`sat` must be positive, got {}", v.value),
                        "give the pump term's bound, or leave it out for none",
                    ));
                }
                Some(v)
            }
        };
        for (v, key) in [(&kp, "kp"), (&kd, "kd"), (&ke, "ke")] {
            self.in_gain_range(v, key)?;
        }
        if let Some(v) = &sat {
            self.in_gain_range(
                &Spanned {
                    value: vec![v.value],
                    span: v.span,
                },
                "sat",
            )?;
        }
        Ok(SpongDesc { kp, kd, ke, sat })
    }

    /// Every entry's size within [`crate::desc::GAIN_RANGE`] (issue 31, item 9).
    fn in_gain_range(&self, v: &Spanned<Vec<f64>>, key: &str) -> Result<()> {
        let (lo, hi) = crate::desc::GAIN_RANGE;
        if let Some(x) = v.value.iter().find(|x| !(lo..=hi).contains(&x.abs())) {
            return Err(self.err(
                ErrorKind::InvalidValue,
                v.span,
                format!("`{key}` has the entry {x:e}, whose size is outside [{lo:e}, {hi:e}]"),
                "the command line's range for gains: a larger or smaller gain is refused there too",
            ));
        }
        Ok(())
    }

    fn all_positive(&self, v: &Spanned<Vec<f64>>, key: &str, hint: &str) -> Result<()> {
        if let Some(x) = v.value.iter().find(|x| **x <= 0.0) {
            return Err(self.err(
                ErrorKind::InvalidValue,
                v.span,
                format!("`{key}` has the entry {x}, which is not positive"),
                hint,
            ));
        }
        Ok(())
    }
}
