//! The default catch (Bryson's weights, `R` raised until the torque over the switching region
//! fits) is a stabilizing LQR for every system, the scaling chains included: every
//! closed-loop pole in the open left half-plane. The chains have no `[control]` table; their
//! upright is the straight-up chain (th1 = pi/2 from the +x axis, the relative angles 0).
//! chain-8 once got a pole at +1.29 here, from a Riccati solution that was not the stabilizing
//! one (`controller::lqr::care` now checks both ends of its refinement).

use controller::switch::{default_catch, Tolerances};
use controller::SwitchRule;
use dynamics_api::{System, Vector, Visitor};
use std::f64::consts::FRAC_PI_2;

struct Check;

impl Visitor for Check {
    type Output = (String, Vec<(f64, f64)>);
    fn visit<const N: usize, S: System<N> + Clone + Send + Sync + 'static>(
        self,
        s: &S,
    ) -> Self::Output {
        let name = s.info().name.to_string();
        let (q1, q2, e_des) = match s.defaults() {
            Some(d) => (d.upright_q1, d.upright_q2, d.energy_target),
            None => {
                let q1 = Vector::<N>::zeros();
                (q1, FRAC_PI_2, s.potential(&q1, FRAC_PI_2))
            }
        };
        let rule = SwitchRule::for_system(s, q1, q2, e_des, &Tolerances::default())
            .unwrap_or_else(|e| panic!("{name}: switching rule: {e}"));
        let (_, law) =
            default_catch(s, &rule, None).unwrap_or_else(|e| panic!("{name}: default catch: {e}"));
        let poles = law.closed_loop_poles(s);
        assert_eq!(poles.len(), 2 * N + 2, "{name}");
        (name, poles)
    }
}

#[test]
fn the_default_catch_stabilizes_every_system() {
    for name in systems::NAMES {
        let (name, poles) = systems::visit(name, Check).unwrap();
        let worst = poles.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
        assert!(
            worst < 0.0,
            "{name}: closed-loop pole with real part {worst} (poles {poles:?})"
        );
    }
}
