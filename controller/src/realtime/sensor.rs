//! What a rig's sensors read of the plant: the simulator's, and the embedded plant's (one
//! function, so that a loop run through the C ABI reads what `simulate --rig` reads).

use super::{Reading, Rig, Velocity};
use crate::sim::{normal_draw, Noise};
use crate::state::State;
use dynamics_api::Vector;
use std::f64::consts::PI;

/// Joint `j`'s angle `q` as `rig` reads it at sample instant `instant`: plus white noise of
/// [`Rig::noise`] counts (a pure function of `seed`, `instant` and `j`), then rounded to the
/// encoder's counts (`round(q / quantum) quantum`; unchanged on a joint without encoder).
pub fn read_angle(rig: &Rig, seed: u64, instant: u64, j: usize, q: f64) -> f64 {
    let step = rig.quantum(j);
    let unit = if step > 0.0 { step } else { 2.0 * PI / 2048.0 };
    let noisy = if rig.noise > 0.0 {
        q + rig.noise * unit * normal_draw(seed ^ 0x7269_6700, instant, j as u64)
    } else {
        q
    };
    if step > 0.0 {
        (noisy / step).round() * step
    } else {
        noisy
    }
}

/// What the sensors read of the state `x` at sample instant `instant`, and the state with the
/// measurement noise (`noise`, on the whole state) added: without a rig that noisy state
/// itself; with one, each angle through [`read_angle`] and the velocities only when the
/// rig measures them ([`Velocity::Exact`]).
pub fn read<const N: usize>(
    x: &State<N>,
    noise: Option<&Noise<N>>,
    rig: Option<&Rig>,
    instant: u64,
) -> (Reading<N>, State<N>) {
    let y = match noise {
        Some(n) => x.add_scaled(1.0, &n.at(instant)),
        None => *x,
    };
    let Some(rig) = rig else {
        return (Reading::exact(&y), y);
    };
    let seed = rig.seed ^ noise.map_or(0, |n| n.seed);
    let angle = |q: f64, j: usize| read_angle(rig, seed, instant, j, q);
    let q1 = Vector::<N>::from_fn(|j, _| angle(y.q1[j], j));
    let q2 = angle(y.q2, N);
    let qdot = match rig.velocity {
        Velocity::Exact => Some((y.q1dot, y.q2dot)),
        _ => None,
    };
    (Reading { q1, q2, qdot }, y)
}
