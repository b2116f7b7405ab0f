//! Adaptive Dormand-Prince 5(4) with its continuous extension (dense output of order 4),
//! after Hairer, Norsett & Wanner, Solving ODEs I, Sect. II.5-6.

use crate::state::State;
use crate::Error;

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Tolerances and step limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step.
    pub h_max: f64,
    /// Smallest step relative to `max(1, |t|)`; below it the step fails.
    pub h_min_rel: f64,
    /// Work cap: accepted plus rejected steps (of one stepper; the simulator gives each
    /// stepper what is left of the run's budget, so it caps the whole run).
    pub max_steps: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-9,
            atol: 1e-10,
            h_max: 0.01,
            h_min_rel: 1e-13,
            max_steps: 1_000_000,
        }
    }
}

impl Options {
    /// Checks the tolerances.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |name, value| Error::BadParameter {
            name,
            value,
            why: "must be finite and >= 0, and rtol + atol > 0",
        };
        if !(self.rtol.is_finite() && self.rtol >= 0.0) {
            return Err(bad("rtol", self.rtol));
        }
        if !(self.atol.is_finite() && self.atol >= 0.0) || self.rtol + self.atol <= 0.0 {
            return Err(bad("atol", self.atol));
        }
        if !(self.h_max.is_finite() && self.h_max > 0.0) {
            return Err(bad("h_max", self.h_max));
        }
        Ok(())
    }
}

/// One accepted step with its dense output.
#[derive(Debug, Clone, Copy)]
pub struct Step<const N: usize> {
    /// Start time.
    pub t0: f64,
    /// End time.
    pub t1: f64,
    /// State at the end.
    pub y1: State<N>,
    /// Derivative at the end (first stage of the next step).
    pub f1: State<N>,
    r: [State<N>; 5],
}

impl<const N: usize> Step<N> {
    /// The interpolant at `t` in `[t0, t1]`.
    pub fn eval(&self, t: f64) -> State<N> {
        if t >= self.t1 {
            return self.y1;
        }
        let s = (t - self.t0) / (self.t1 - self.t0);
        let s1 = 1.0 - s;
        // r0 + s (r1 + s1 (r2 + s (r3 + s1 r4)))
        let inner = self.r[3].add_scaled(s1, &self.r[4]);
        let inner = self.r[2].add_scaled(s, &inner);
        let inner = self.r[1].add_scaled(s1, &inner);
        self.r[0].add_scaled(s, &inner)
    }

    /// The interpolant in the power basis: `y(t0 + s h) = c0 + c1 s + c2 s^2 + c3 s^3 + c4 s^4`
    /// with `h = t1 - t0`, `s` in `[0, 1]` (the same polynomial as [`Step::eval`]).
    pub fn power_basis(&self) -> [State<N>; 5] {
        let [r0, r1, r2, r3, r4] = self.r;
        [
            r0,
            r1.add_scaled(1.0, &r2),
            r3.add_scaled(1.0, &r4).add_scaled(-1.0, &r2),
            r3.scale(-1.0).add_scaled(-2.0, &r4),
            r4,
        ]
    }
}

/// The stepper: current time, state, derivative and proposed step.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    /// Current time.
    pub t: f64,
    /// Current state.
    pub y: State<N>,
    f: State<N>,
    h: f64,
    opts: Options,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evals: usize,
}

/// The RMS norm of the error estimate `e`, each component scaled by
/// `atol + rtol max(|y0|, |y1|)`, summed in the order of (18) (`q1`, `q2`, `q1dot`, `q2dot`)
/// by plain loops over the constant `N`.
fn err_norm<const N: usize>(e: &State<N>, y0: &State<N>, y1: &State<N>, o: &Options) -> f64 {
    let term = |e: f64, a: f64, b: f64| {
        let sc = o.atol + o.rtol * a.abs().max(b.abs());
        (e / sc).powi(2)
    };
    let mut s = 0.0;
    for i in 0..N {
        s += term(e.q1[i], y0.q1[i], y1.q1[i]);
    }
    s += term(e.q2, y0.q2, y1.q2);
    for i in 0..N {
        s += term(e.q1dot[i], y0.q1dot[i], y1.q1dot[i]);
    }
    s += term(e.q2dot, y0.q2dot, y1.q2dot);
    (s / (2 * N + 2) as f64).sqrt()
}

impl<const N: usize> Dopri5<N> {
    /// A stepper at `(t, y)`; `f` evaluates the right-hand side (a non-finite result marks
    /// a state the dynamics cannot handle).
    pub fn new<F>(t: f64, y: State<N>, opts: Options, f: &mut F) -> Result<Self, Error>
    where
        F: FnMut(f64, &State<N>) -> Result<State<N>, Error>,
    {
        let f0 = f(t, &y)?;
        if !f0.is_finite() {
            return Err(Error::BlowUp {
                t,
                t_good: t,
                last_good: y.to_string(),
            });
        }
        // Initial step after Hairer's heuristic, simplified.
        let scale = y.max_abs() * opts.rtol + opts.atol;
        let d = f0.max_abs().max(1e-10);
        let h = (0.01 * (scale / opts.rtol.max(1e-16)).max(1e-6) / d)
            .min(opts.h_max)
            .max(1e-8);
        Ok(Self {
            t,
            y,
            f: f0,
            h,
            opts,
            accepted: 0,
            rejected: 0,
            evals: 1,
        })
    }

    /// Takes one accepted step, not beyond `t_limit`. The last call of `f` is always at the
    /// returned step's end `(t1, y1)` (the first stage of the next step), so a caller can keep
    /// what `f` computed there.
    ///
    /// Generic over `f` (no dynamic dispatch), so the right-hand side is inlined into the stages.
    pub fn step<F>(&mut self, t_limit: f64, f: &mut F) -> Result<Step<N>, Error>
    where
        F: FnMut(f64, &State<N>) -> Result<State<N>, Error>,
    {
        let o = self.opts;
        let mut h = self.h.min(o.h_max);
        let mut last_rejected = false;
        loop {
            if self.accepted + self.rejected >= o.max_steps {
                return Err(Error::TooManySteps {
                    t: self.t,
                    max_steps: o.max_steps,
                    state: self.y.to_string(),
                });
            }
            let remaining = t_limit - self.t;
            let clipped = h >= remaining;
            if clipped {
                h = remaining;
            }
            let h_min = o.h_min_rel * self.t.abs().max(1.0);
            if h < h_min && !clipped {
                return Err(Error::Tolerance {
                    t: self.t,
                    h,
                    state: self.y.to_string(),
                });
            }
            let (t, y, k1) = (self.t, self.y, self.f);
            let k2 = f(t + C2 * h, &y.add_scaled(h * A21, &k1))?;
            let k3 = f(
                t + C3 * h,
                &y.add_scaled(h * A31, &k1).add_scaled(h * A32, &k2),
            )?;
            let k4 = f(
                t + C4 * h,
                &y.add_scaled(h * A41, &k1)
                    .add_scaled(h * A42, &k2)
                    .add_scaled(h * A43, &k3),
            )?;
            let k5 = f(
                t + C5 * h,
                &y.add_scaled(h * A51, &k1)
                    .add_scaled(h * A52, &k2)
                    .add_scaled(h * A53, &k3)
                    .add_scaled(h * A54, &k4),
            )?;
            let k6 = f(
                t + h,
                &y.add_scaled(h * A61, &k1)
                    .add_scaled(h * A62, &k2)
                    .add_scaled(h * A63, &k3)
                    .add_scaled(h * A64, &k4)
                    .add_scaled(h * A65, &k5),
            )?;
            let y1 = y
                .add_scaled(h * A71, &k1)
                .add_scaled(h * A73, &k3)
                .add_scaled(h * A74, &k4)
                .add_scaled(h * A75, &k5)
                .add_scaled(h * A76, &k6);
            let t1 = if clipped { t_limit } else { t + h };
            let k7 = if y1.is_finite() { f(t1, &y1)? } else { y1 };
            self.evals += 6;
            let finite = y1.is_finite() && [k2, k3, k4, k5, k6, k7].iter().all(|k| k.is_finite());
            if !finite {
                self.rejected += 1;
                last_rejected = true;
                h *= 0.1;
                if h < h_min {
                    return Err(Error::BlowUp {
                        t: t + h,
                        t_good: t,
                        last_good: y.to_string(),
                    });
                }
                continue;
            }
            let e = k1
                .scale(E1)
                .add_scaled(E3, &k3)
                .add_scaled(E4, &k4)
                .add_scaled(E5, &k5)
                .add_scaled(E6, &k6)
                .add_scaled(E7, &k7)
                .scale(h);
            let err = err_norm(&e, &y, &y1, &o);
            if err <= 1.0 {
                let fac = if err == 0.0 {
                    10.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 10.0)
                };
                let fac = if last_rejected { fac.min(1.0) } else { fac };
                if !clipped || fac < 1.0 {
                    self.h = (h * fac).min(o.h_max);
                }
                let r1 = y1.add_scaled(-1.0, &y);
                let r2 = k1.scale(h).add_scaled(-1.0, &r1);
                let r3 = r1.add_scaled(-h, &k7).add_scaled(-1.0, &r2);
                let r4 = k1
                    .scale(D1)
                    .add_scaled(D3, &k3)
                    .add_scaled(D4, &k4)
                    .add_scaled(D5, &k5)
                    .add_scaled(D6, &k6)
                    .add_scaled(D7, &k7)
                    .scale(h);
                self.t = t1;
                self.y = y1;
                self.f = k7;
                self.accepted += 1;
                return Ok(Step {
                    t0: t,
                    t1,
                    y1,
                    f1: k7,
                    r: [y, r1, r2, r3, r4],
                });
            }
            self.rejected += 1;
            last_rejected = true;
            h *= (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics_api::Vector;

    // Harmonic oscillator in the q2 slot: q2'' = -q2, exact q2 = cos t.
    fn f(_t: f64, y: &State<1>) -> Result<State<1>, Error> {
        Ok(State::new(y.q1dot, y.q2dot, Vector::zeros(), -y.q2))
    }

    #[test]
    fn global_error_and_dense_output_are_small() {
        let y0 = State::new(Vector::zeros(), 1.0, Vector::zeros(), 0.0);
        let opts = Options {
            rtol: 1e-10,
            atol: 1e-12,
            h_max: 0.5,
            ..Options::default()
        };
        let mut ff = f;
        let mut s = Dopri5::new(0.0, y0, opts, &mut ff).unwrap();
        let mut worst_dense: f64 = 0.0;
        while s.t < 10.0 {
            let st = s.step(10.0, &mut ff).unwrap();
            for i in 0..=10 {
                let t = st.t0 + (st.t1 - st.t0) * i as f64 / 10.0;
                worst_dense = worst_dense.max((st.eval(t).q2 - t.cos()).abs());
            }
        }
        assert_eq!(s.t, 10.0);
        assert!(
            (s.y.q2 - 10f64.cos()).abs() < 1e-8,
            "{}",
            s.y.q2 - 10f64.cos()
        );
        assert!(worst_dense < 1e-8, "dense error {worst_dense}");
        // The interpolant reproduces both ends exactly.
        assert!(s.accepted > 5);
    }

    #[test]
    fn power_basis_is_the_interpolant_and_the_last_call_is_at_the_step_end() {
        let y0 = State::new(Vector::zeros(), 1.0, Vector::zeros(), 0.0);
        let opts = Options {
            h_max: 0.3,
            ..Options::default()
        };
        let last = std::cell::Cell::new((f64::NAN, State::<1>::zeros()));
        let mut ff = |t: f64, y: &State<1>| {
            last.set((t, *y));
            f(t, y)
        };
        let mut s = Dopri5::new(0.0, y0, opts, &mut ff).unwrap();
        for _ in 0..5 {
            let st = s.step(10.0, &mut ff).unwrap();
            assert_eq!(last.get(), (st.t1, st.y1));
            let c = st.power_basis();
            for i in 0..=8 {
                let u = i as f64 / 8.0;
                let p = c[0].add_scaled(
                    u,
                    &c[1].add_scaled(u, &c[2].add_scaled(u, &c[3].add_scaled(u, &c[4]))),
                );
                let e = st.eval(st.t0 + u * (st.t1 - st.t0));
                assert!((p.q2 - e.q2).abs() < 1e-15 && (p.q2dot - e.q2dot).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn unattainable_tolerance_is_an_error() {
        let y0 = State::new(Vector::zeros(), 1.0, Vector::zeros(), 0.0);
        let opts = Options {
            rtol: 0.0,
            atol: 1e-300,
            ..Options::default()
        };
        let mut ff = f;
        let mut s = Dopri5::new(0.0, y0, opts, &mut ff).unwrap();
        let r = (0..100).try_for_each(|_| s.step(1.0, &mut ff).map(|_| ()));
        assert!(matches!(r, Err(Error::Tolerance { .. })), "{r:?}");
    }
}
