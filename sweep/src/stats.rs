//! Success rates with Wilson score intervals, and medians.

/// `z` for a two-sided 95% interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval for `k` successes in `n` trials at `z` (`(0, 1)` when `n = 0`).
pub fn wilson(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let den = 1.0 + z2 / n;
    let center = (p + z2 / (2.0 * n)) / den;
    let half = z / den * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((center - half).max(0.0), (center + half).min(1.0))
}

/// The median of `v` (mean of the two middle values for an even count); `None` if empty.
pub fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_against_a_hand_computed_case() {
        // k = 8, n = 10, z = 1.96: p = 0.8, z^2 = 3.8416, den = 1.38416,
        // center = (0.8 + 0.19208) / 1.38416 = 0.716738, half = 1.96 / 1.38416
        // * sqrt(0.016 + 0.009604) = 1.416021 * 0.160012 = 0.226581.
        let (lo, hi) = wilson(8, 10, 1.96);
        assert!((lo - 0.490157).abs() < 1e-5, "{lo}");
        assert!((hi - 0.943319).abs() < 1e-5, "{hi}");
        // All successes: the upper end is 1, the lower n / (n + z^2).
        let (lo, hi) = wilson(20, 20, 1.96);
        assert!((lo - 20.0 / (20.0 + 3.8416)).abs() < 1e-12 && hi == 1.0);
        assert_eq!(wilson(0, 0, Z95), (0.0, 1.0));
    }

    #[test]
    fn medians() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
    }
}
