//! Locating event times on a dense output by bracketing to float precision.

/// The first `t` in `(t0, t1]` where `g` goes from `< 0` to `>= 0`, if any.
///
/// `g` is sampled at `samples + 1` evenly spaced points so that several crossings in one
/// interval are told apart; the first bracket is then bisected until its ends are adjacent
/// floats. `g0` is the value at `t0`; an exact zero there is not a crossing (the caller's
/// re-trigger guard decides whether an event function is armed at all).
pub fn first_crossing(
    g: &mut dyn FnMut(f64) -> f64,
    t0: f64,
    g0: f64,
    t1: f64,
    samples: usize,
) -> Option<f64> {
    let samples = samples.max(1);
    let mut ta = t0;
    let mut ga = g0;
    for i in 1..=samples {
        let tb = if i == samples {
            t1
        } else {
            t0 + (t1 - t0) * (i as f64 / samples as f64)
        };
        let gb = g(tb);
        if ga < 0.0 && gb >= 0.0 {
            return Some(bisect(g, ta, tb));
        }
        ta = tb;
        ga = gb;
    }
    None
}

/// Bisection on `[a, b]` with `g(a) < 0 <= g(b)`: returns the smallest float found with
/// `g >= 0`, within one float spacing of the crossing.
pub fn bisect(g: &mut dyn FnMut(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if g(m) >= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_crossings_in_one_interval_finds_the_first() {
        // g < 0 except on (0.3, 0.35) and (0.7, 0.9); a check of the ends alone misses both.
        let mut g = |t: f64| -(t - 0.3) * (t - 0.35) * (t - 0.7) * (t - 0.9);
        let g0 = g(0.0);
        assert!(g0 < 0.0 && g(1.0) < 0.0);
        let t = first_crossing(&mut g, 0.0, g0, 1.0, 16).unwrap();
        assert!((t - 0.3).abs() <= 2.0 * f64::EPSILON, "t = {t}");
    }

    #[test]
    fn event_exactly_at_the_right_end() {
        let mut g = |t: f64| t - 0.5;
        let t = first_crossing(&mut g, 0.25, -0.25, 0.5, 4).unwrap();
        assert_eq!(t, 0.5);
    }

    #[test]
    fn zero_at_the_left_end_is_not_a_crossing() {
        let mut g = |t: f64| t;
        assert!(first_crossing(&mut g, 0.0, 0.0, 1.0, 4).is_none());
    }

    #[test]
    fn bracketing_reaches_float_precision() {
        let root = std::f64::consts::FRAC_PI_4;
        let mut g = |t: f64| t.sin() - t.cos();
        let t = first_crossing(&mut g, 0.0, -1.0, 1.0, 4).unwrap();
        assert!((t - root).abs() <= 2.0 * f64::EPSILON * root);
    }
}
