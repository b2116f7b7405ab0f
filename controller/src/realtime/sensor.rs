//! What a rig's encoders read of a joint: the simulator's sensors, and the embedded plant's
//! (one function, so that a loop run through the C ABI reads what `simulate --rig` reads).

use super::Rig;
use crate::sim::normal_draw;
use std::f64::consts::PI;

impl Rig {
    /// Joint `j`'s angle `q` as the rig reads it at sample instant `instant`: plus white
    /// noise of [`Rig::noise`] counts (a pure function of `seed`, `instant` and `j`), then
    /// rounded to the encoder's counts (`round(q / quantum) quantum`; unchanged on a joint
    /// without encoder).
    pub fn read_angle(&self, seed: u64, instant: u64, j: usize, q: f64) -> f64 {
        let step = self.quantum(j);
        let unit = if step > 0.0 { step } else { 2.0 * PI / 2048.0 };
        let noisy = if self.noise > 0.0 {
            q + self.noise * unit * normal_draw(seed ^ 0x7269_6700, instant, j as u64)
        } else {
            q
        };
        if step > 0.0 {
            (noisy / step).round() * step
        } else {
            noisy
        }
    }
}
