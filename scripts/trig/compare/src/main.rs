//! The previous `dynamics_api::trig` kernel (pi/16 table, Taylor degree 9 and 10) against the
//! pi/64 table with degree 7 and 6 (the one kept) and 7 and 8, and the C library: the largest
//! and mean ulp error against `f64::sin_cos`, and the cost of a call (independent calls through
//! a function pointer, and a dependent chain), interleaved, in thread CPU time.
//! `cargo run --release` from this directory (a crate outside the workspace).
#![allow(clippy::all)]
const REDUCTION_BOUND: f64 = 1_048_576.0;
use std::hint::black_box;
/// `16 / pi`.
const SIXTEEN_OVER_PI: f64 = 5.092958178940651;
/// `pi / 16 = P1 + P2 + P3 + P4` (to about 2^-146), the first three with 30 significant
/// bits, so that `k P1`, `k P2` and `k P3` are exact for `|k| < 2^23` (which
/// `|x| <= REDUCTION_BOUND` keeps). Three parts are not enough: near a zero of `sin` or `cos`
/// at `|x|` about 10^6 the rounding of `k P3` was 10 ulp of the result.
const P1: f64 = 0.19634954095818102;
const P2: f64 = -1.0881894615000914e-10;
const P3: f64 = -4.3792929961935226e-20;
const P4: f64 = -1.4188898259402752e-29;
/// `1.5 * 2^52`: adding it rounds a number of magnitude below 2^51 to an integer, held in
/// the low bits of the sum's significand (round to nearest even, no call to `round`).
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// `[sin a head, sin a tail, cos a head, cos a tail]` for `a = j pi/16`, `j = 0..32`; each
/// head is `sin a` (or `cos a`) rounded to f64, the tail the rounded remainder (from a
/// 400-bit evaluation; the tests check the identities the table must satisfy).
#[allow(clippy::approx_constant)]
static TABLE: [[f64; 4]; 32] = [
    [0.0, 0.0, 1.0, 0.0],
    [
        0.19509032201612828,
        -7.991079068461731e-18,
        0.9807852804032304,
        1.8546939997825006e-17,
    ],
    [
        0.3826834323650898,
        -1.0050772696461588e-17,
        0.9238795325112867,
        1.7645047084336677e-17,
    ],
    [
        0.5555702330196022,
        4.709410940561677e-17,
        0.8314696123025452,
        1.4073856984728024e-18,
    ],
    [
        0.7071067811865476,
        -4.833646656726457e-17,
        0.7071067811865476,
        -4.833646656726457e-17,
    ],
    [
        0.8314696123025452,
        1.4073856984728024e-18,
        0.5555702330196022,
        4.709410940561677e-17,
    ],
    [
        0.9238795325112867,
        1.7645047084336677e-17,
        0.3826834323650898,
        -1.0050772696461588e-17,
    ],
    [
        0.9807852804032304,
        1.8546939997825006e-17,
        0.19509032201612828,
        -7.991079068461731e-18,
    ],
    [1.0, 0.0, 0.0, 0.0],
    [
        0.9807852804032304,
        1.8546939997825006e-17,
        -0.19509032201612828,
        7.991079068461731e-18,
    ],
    [
        0.9238795325112867,
        1.7645047084336677e-17,
        -0.3826834323650898,
        1.0050772696461588e-17,
    ],
    [
        0.8314696123025452,
        1.4073856984728024e-18,
        -0.5555702330196022,
        -4.709410940561677e-17,
    ],
    [
        0.7071067811865476,
        -4.833646656726457e-17,
        -0.7071067811865476,
        4.833646656726457e-17,
    ],
    [
        0.5555702330196022,
        4.709410940561677e-17,
        -0.8314696123025452,
        -1.4073856984728024e-18,
    ],
    [
        0.3826834323650898,
        -1.0050772696461588e-17,
        -0.9238795325112867,
        -1.7645047084336677e-17,
    ],
    [
        0.19509032201612828,
        -7.991079068461731e-18,
        -0.9807852804032304,
        -1.8546939997825006e-17,
    ],
    [0.0, 0.0, -1.0, 0.0],
    [
        -0.19509032201612828,
        7.991079068461731e-18,
        -0.9807852804032304,
        -1.8546939997825006e-17,
    ],
    [
        -0.3826834323650898,
        1.0050772696461588e-17,
        -0.9238795325112867,
        -1.7645047084336677e-17,
    ],
    [
        -0.5555702330196022,
        -4.709410940561677e-17,
        -0.8314696123025452,
        -1.4073856984728024e-18,
    ],
    [
        -0.7071067811865476,
        4.833646656726457e-17,
        -0.7071067811865476,
        4.833646656726457e-17,
    ],
    [
        -0.8314696123025452,
        -1.4073856984728024e-18,
        -0.5555702330196022,
        -4.709410940561677e-17,
    ],
    [
        -0.9238795325112867,
        -1.7645047084336677e-17,
        -0.3826834323650898,
        1.0050772696461588e-17,
    ],
    [
        -0.9807852804032304,
        -1.8546939997825006e-17,
        -0.19509032201612828,
        7.991079068461731e-18,
    ],
    [-1.0, 0.0, 0.0, 0.0],
    [
        -0.9807852804032304,
        -1.8546939997825006e-17,
        0.19509032201612828,
        -7.991079068461731e-18,
    ],
    [
        -0.9238795325112867,
        -1.7645047084336677e-17,
        0.3826834323650898,
        -1.0050772696461588e-17,
    ],
    [
        -0.8314696123025452,
        -1.4073856984728024e-18,
        0.5555702330196022,
        4.709410940561677e-17,
    ],
    [
        -0.7071067811865476,
        4.833646656726457e-17,
        0.7071067811865476,
        -4.833646656726457e-17,
    ],
    [
        -0.5555702330196022,
        -4.709410940561677e-17,
        0.8314696123025452,
        1.4073856984728024e-18,
    ],
    [
        -0.3826834323650898,
        1.0050772696461588e-17,
        0.9238795325112867,
        1.7645047084336677e-17,
    ],
    [
        -0.19509032201612828,
        7.991079068461731e-18,
        0.9807852804032304,
        1.8546939997825006e-17,
    ],
];


#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let r2 = r * r;
    let s = r + r * r2 * ((((r2 * (1.0 / 362_880.0)) + (-1.0 / 5040.0)) * r2 + 1.0 / 120.0) * r2 + (-1.0 / 6.0));
    let cm1 = r2 * (((((r2 * (-1.0 / 3_628_800.0)) + 1.0 / 40_320.0) * r2 + (-1.0 / 720.0)) * r2 + 1.0 / 24.0) * r2 + (-0.5));
    (s, cm1)
}
#[inline]
pub fn old(x: f64) -> (f64, f64) {
    if x.abs() > REDUCTION_BOUND { return x.sin_cos(); }
    let t = x * SIXTEEN_OVER_PI + ROUNDER;
    let k = t - ROUNDER;
    let r = (((x - k * P1) - k * P2) - k * P3) - k * P4;
    let [sh, sl, ch, cl] = TABLE[(t.to_bits() & 31) as usize];
    let (s, cm1) = kernel(r);
    (sh + (sl + (sh * cm1 + ch * s)), ch + (cl + (ch * cm1 - sh * s)))
}
#[path = "../../../../dynamics-api/src/trig/table.rs"]
mod table;
use table::TABLE as T64;
const FINE_BOUND: f64 = 262_144.0;
#[inline(always)]
fn kernel64(r: f64) -> (f64, f64) {
    let r2 = r * r;
    let s = r + r * r2 * (((r2 * (-1.0 / 5040.0)) + 1.0 / 120.0) * r2 + (-1.0 / 6.0));
    let cm1 = r2 * ((((r2 * (-1.0 / 720.0)) + 1.0 / 24.0) * r2) + (-0.5));
    (s, cm1)
}
#[inline(always)]
fn kernel64b(r: f64) -> (f64, f64) {
    let r2 = r * r;
    let s = r + r * r2 * (((r2 * (-1.0 / 5040.0)) + 1.0 / 120.0) * r2 + (-1.0 / 6.0));
    let cm1 = r2 * (((((r2 * (1.0 / 40_320.0)) + (-1.0 / 720.0)) * r2 + 1.0 / 24.0) * r2) + (-0.5));
    (s, cm1)
}
#[inline]
pub fn fine(x: f64) -> (f64, f64) {
    if x.abs() > FINE_BOUND { return x.sin_cos(); }
    let t = x * (4.0 * SIXTEEN_OVER_PI) + ROUNDER;
    let k = t - ROUNDER;
    let r = (((x - k * (P1 / 4.0)) - k * (P2 / 4.0)) - k * (P3 / 4.0)) - k * (P4 / 4.0);
    let [sh, sl, ch, cl] = T64[(t.to_bits() & 127) as usize];
    let (s, cm1) = kernel64(r);
    (sh + (sl + (sh * cm1 + ch * s)), ch + (cl + (ch * cm1 - sh * s)))
}
#[inline]
pub fn fine8(x: f64) -> (f64, f64) {
    if x.abs() > FINE_BOUND { return x.sin_cos(); }
    let t = x * (4.0 * SIXTEEN_OVER_PI) + ROUNDER;
    let k = t - ROUNDER;
    let r = (((x - k * (P1 / 4.0)) - k * (P2 / 4.0)) - k * (P3 / 4.0)) - k * (P4 / 4.0);
    let [sh, sl, ch, cl] = T64[(t.to_bits() & 127) as usize];
    let (s, cm1) = kernel64b(r);
    (sh + (sl + (sh * cm1 + ch * s)), ch + (cl + (ch * cm1 - sh * s)))
}
fn ulps(a: f64, b: f64) -> u64 {
    fn key(x: f64) -> i64 { let b = x.to_bits() as i64; if b < 0 { i64::MIN - b } else { b } }
    key(a).abs_diff(key(b))
}
fn cpu() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64
}
struct Rng(u64);
impl Rng { fn next(&mut self) -> f64 { self.0 ^= self.0 << 13; self.0 ^= self.0 >> 7; self.0 ^= self.0 << 17; (self.0 >> 11) as f64 / (1u64 << 53) as f64 } }
fn main() {
    let fs: [(&str, fn(f64) -> (f64, f64)); 3] = [("old pi/16 deg 9/10", old), ("pi/64 deg 7/6", fine), ("pi/64 deg 7/8", fine8)];
    let mut rng = Rng(0x9e3779b97f4a7c15);
    for (lo, hi, n) in [(-2.0 * std::f64::consts::PI, 2.0 * std::f64::consts::PI, 4_000_000), (-100.0, 100.0, 1_000_000), (-FINE_BOUND, FINE_BOUND, 1_000_000)] {
        let xs: Vec<f64> = (0..n).map(|_| lo + (hi - lo) * rng.next()).collect();
        for (name, f) in fs {
            let (mut es, mut ec, mut wx) = (0, 0, 0.0);
            let mut sum = 0u64;
            for &x in &xs { let (s, c) = f(x); let (a, b) = (ulps(s, x.sin()), ulps(c, x.cos())); sum += a + b; if a.max(b) > es.max(ec) { wx = x; } es = es.max(a); ec = ec.max(b); }
            println!("[{lo:.3}, {hi:.3}] {name}: max ulp sin {es} cos {ec} (worst x {wx:e}), mean {:.4}", sum as f64 / (2 * n) as f64);
        }
    }
    // near table boundaries
    for (name, f) in fs {
        let (mut es, mut ec) = (0, 0);
        for j in -1000i64..1000 { for d in [-1e-9, -1e-12, 0.0, 1e-12, 1e-9, std::f64::consts::PI/256.0, -std::f64::consts::PI/256.0, std::f64::consts::PI/128.0 - 1e-15] {
            let x = j as f64 * std::f64::consts::PI / 64.0 + d; let (s, c) = f(x); es = es.max(ulps(s, x.sin())); ec = ec.max(ulps(c, x.cos())); } }
        println!("near multiples of pi/64, {name}: max ulp sin {es} cos {ec}");
    }
    // throughput through a pointer, interleaved; and latency (dependent chain)
    let xs: Vec<f64> = (0..1024).map(|_| -3.2 + 6.4 * rng.next()).collect();
    let mut thr = vec![Vec::new(); 4];
    let mut lat = vec![Vec::new(); 4];
    let all: [fn(f64) -> (f64, f64); 4] = [old, fine, fine8, f64::sin_cos];
    for _ in 0..301 {
        for (k, f) in all.iter().enumerate() {
            let f = black_box(*f);
            let t0 = cpu();
            for &x in &xs { black_box(f(black_box(x))); }
            thr[k].push((cpu() - t0) / 1024.0);
            let t0 = cpu();
            let mut acc = 0.0;
            for &x in &xs { let (s, c) = f(x + acc * 1e-30); acc = s + c; }
            black_box(acc);
            lat[k].push((cpu() - t0) / 1024.0);
        }
    }
    let med = |v: &mut Vec<f64>| { v.sort_by(f64::total_cmp); v[v.len() / 2] };
    for (k, name) in ["old pi/16 deg 9/10", "pi/64 deg 7/6", "pi/64 deg 7/8", "f64::sin_cos"].iter().enumerate() {
        println!("{name}: {:.2} ns per call (independent calls, through a pointer), {:.2} ns (dependent chain)", med(&mut thr[k]), med(&mut lat[k]));
    }
}
