//! `dynamics_api::trig` against the C library's `sin` and `cos` (`f64::sin`, `f64::cos`).

use dynamics_api::trig::{cos, sin, sin_cos, REDUCTION_BOUND};
use proptest::prelude::*;
use rand::{rngs::SmallRng, Rng, SeedableRng};
use std::f64::consts::PI;

/// Distance in units in the last place between two numbers (both zeros are one point).
fn ulps(a: f64, b: f64) -> u64 {
    fn key(x: f64) -> i64 {
        let b = x.to_bits() as i64;
        if b < 0 {
            i64::MIN - b
        } else {
            b
        }
    }
    key(a).abs_diff(key(b))
}

/// The largest ulp error of `sin_cos` over `xs` as `(sin, cos, worst x)`; `sin` and `cos`
/// must agree with it bit for bit.
fn max_ulps(xs: impl Iterator<Item = f64>) -> (u64, u64, f64) {
    let (mut es, mut ec, mut worst, mut we) = (0, 0, 0.0, 0);
    for x in xs {
        let (s, c) = sin_cos(x);
        assert_eq!(s.to_bits(), sin(x).to_bits(), "sin({x:e})");
        assert_eq!(c.to_bits(), cos(x).to_bits(), "cos({x:e})");
        let (a, b) = (ulps(s, x.sin()), ulps(c, x.cos()));
        es = es.max(a);
        ec = ec.max(b);
        if a.max(b) > we {
            we = a.max(b);
            worst = x;
        }
    }
    (es, ec, worst)
}

fn check(name: &str, xs: impl Iterator<Item = f64>) {
    let (s, c, x) = max_ulps(xs);
    println!("{name}: max ulp error sin {s}, cos {c} (worst at x = {x:e})");
    assert!(
        s <= 2 && c <= 2,
        "{name}: sin {s} ulp, cos {c} ulp at x = {x:e}"
    );
}

#[test]
fn within_two_ulp_on_the_angles_the_dynamics_see() {
    let mut rng = SmallRng::seed_from_u64(1);
    check(
        "uniform on [-2 pi, 2 pi]",
        (0..4_000_000).map(|_| rng.gen_range(-2.0 * PI..2.0 * PI)),
    );
    check(
        "uniform on [-100, 100]",
        (0..1_000_000).map(|_| rng.gen_range(-100.0..100.0)),
    );
}

#[test]
fn within_two_ulp_up_to_the_reduction_bound() {
    let mut rng = SmallRng::seed_from_u64(2);
    check(
        "uniform on [-2^18, 2^18]",
        (0..1_000_000).map(|_| rng.gen_range(-REDUCTION_BOUND..=REDUCTION_BOUND)),
    );
    check(
        "log-uniform magnitudes 2^-30 to 2^18, both signs",
        (0..1_000_000).map(|_| {
            let m = 2f64.powf(rng.gen_range(-30.0..18.0));
            if rng.gen() {
                m
            } else {
                -m
            }
        }),
    );
}

/// Near the zeros of `sin` and `cos` (the f64 nearest `k pi/2` and its neighbours) the
/// results are small and their ulp fine, so this is where an imprecise reduction shows; also
/// the table's boundaries, the odd multiples of pi/128.
#[test]
fn within_two_ulp_near_zeros_and_table_boundaries() {
    let mut xs = Vec::new();
    let mut push_around = |x: f64| {
        let mut y = x;
        for _ in 0..4 {
            y = y.next_down();
        }
        for _ in 0..9 {
            xs.push(y);
            y = y.next_up();
        }
    };
    let mut rng = SmallRng::seed_from_u64(3);
    for k in -2000i64..=2000 {
        push_around(k as f64 * PI / 2.0);
        push_around((2 * k + 1) as f64 * PI / 128.0);
    }
    for _ in 0..20_000 {
        let k = rng.gen_range(-167_000i64..=167_000);
        push_around(k as f64 * (PI / 2.0));
        let k = rng.gen_range(-5_300_000i64..=5_300_000);
        push_around((2 * k + 1) as f64 * (PI / 128.0));
    }
    xs.retain(|x| x.abs() <= REDUCTION_BOUND);
    check("near k pi/2 and (2k+1) pi/128", xs.into_iter());
}

#[test]
fn tiny_and_subnormal_arguments() {
    for x in [
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE / 1024.0,
        5e-324,
        1e-200,
        1e-20,
        1e-9,
    ] {
        for x in [x, -x] {
            let (s, c) = sin_cos(x);
            assert_eq!(s, x, "sin({x:e})");
            assert_eq!(c, 1.0, "cos({x:e})");
        }
    }
    // The documented difference from the C library: the sign of sin(-0.0).
    assert_eq!(sin_cos(0.0), (0.0, 1.0));
    assert_eq!(sin_cos(-0.0), (0.0, 1.0));
}

#[test]
fn non_finite_arguments_give_nan() {
    for x in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (s, c) = sin_cos(x);
        assert!(s.is_nan() && c.is_nan(), "sin_cos({x}) = ({s}, {c})");
        assert!(sin(x).is_nan() && cos(x).is_nan());
    }
}

#[test]
fn past_the_bound_is_the_c_library() {
    for x in [
        REDUCTION_BOUND.next_up(),
        -REDUCTION_BOUND.next_up(),
        1e7,
        1e22,
        -1e300,
        f64::MAX,
        f64::MIN,
    ] {
        assert_eq!(sin_cos(x), (x.sin(), x.cos()), "x = {x:e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    /// Any bit pattern: no panic; NaN in gives NaN out; finite in gives results in [-1, 1]
    /// within 2 ulp of the C library.
    #[test]
    fn any_bit_pattern(bits in any::<u64>()) {
        let x = f64::from_bits(bits);
        let (s, c) = sin_cos(x);
        if x.is_finite() {
            prop_assert!((-1.0..=1.0).contains(&s) && (-1.0..=1.0).contains(&c));
            prop_assert!(ulps(s, x.sin()) <= 2, "sin({:e}) = {:e}, C library {:e}", x, s, x.sin());
            prop_assert!(ulps(c, x.cos()) <= 2, "cos({:e}) = {:e}, C library {:e}", x, c, x.cos());
        } else {
            prop_assert!(s.is_nan() && c.is_nan());
        }
    }

    /// The odd symmetry of sin, the even one of cos, and sin^2 + cos^2 = 1.
    #[test]
    fn symmetry(x in -REDUCTION_BOUND..REDUCTION_BOUND) {
        let (s, c) = sin_cos(x);
        let (sn, cn) = sin_cos(-x);
        prop_assert!(ulps(-sn, s) <= 2);
        prop_assert!(ulps(cn, c) <= 2);
        prop_assert!((s * s + c * c - 1.0).abs() <= 4.0 * f64::EPSILON);
    }
}
