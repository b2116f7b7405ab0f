//! The elementary functions outside `core`, for this crate, the generated code and
//! `underactuated-rt`: std's with the `std` feature (so that every result on a computer is
//! what it was before the `no_std` build existed, bit for bit), `libm`'s without it (a port of
//! musl's: on 2 million arguments in `[-20, 20]`, `exp` differed from glibc's in the last bit
//! in 10% of them, `cos` 3%, `tanh` 2%, `sqrt` never; correctly rounded or within an ulp
//! either way).

/// `e^x`.
#[inline]
pub fn exp(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.exp();
    #[cfg(not(feature = "std"))]
    return libm::exp(x);
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    #[cfg(feature = "std")]
    return x.sin_cos();
    #[cfg(not(feature = "std"))]
    return (libm::sin(x), libm::cos(x));
}

/// `cos x`.
#[inline]
pub fn cos(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.cos();
    #[cfg(not(feature = "std"))]
    return libm::cos(x);
}

/// `tanh x`.
#[inline]
pub fn tanh(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.tanh();
    #[cfg(not(feature = "std"))]
    return libm::tanh(x);
}

/// `sqrt x` (correctly rounded in both).
#[inline]
pub fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.sqrt();
    #[cfg(not(feature = "std"))]
    return libm::sqrt(x);
}

/// `sqrt(x^2 + y^2)` without undue overflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.hypot(y);
    #[cfg(not(feature = "std"))]
    return libm::hypot(x, y);
}

/// The Euclidean remainder `x mod m` in `[0, |m|)` (std's `rem_euclid`, written out). Without
/// `std` the remainder is libm's `fmod` (exact, so the same bits as `%`): `%` lowers to a call
/// of `fmod` that a C link resolves from `compiler_builtins`, whose host build needs the
/// unwinder's personality routine that a `panic = "abort"` image does not have.
#[inline]
pub fn rem_euclid(x: f64, m: f64) -> f64 {
    #[cfg(feature = "std")]
    let r = x % m;
    #[cfg(not(feature = "std"))]
    let r = libm::fmod(x, m);
    if r < 0.0 {
        r + m.abs()
    } else {
        r
    }
}

/// `x^n` (std's `powi`; without `std`, [`powi_by_squaring`], the same products).
#[inline]
pub fn powi(x: f64, n: i32) -> f64 {
    #[cfg(feature = "std")]
    return x.powi(n);
    #[cfg(not(feature = "std"))]
    return powi_by_squaring(x, n);
}

/// `x^y` (std's `powf`, libm's `pow` without `std`).
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    #[cfg(feature = "std")]
    return x.powf(y);
    #[cfg(not(feature = "std"))]
    return libm::pow(x, y);
}

/// `x^n` by repeated squaring, the sequence of products of `f64::powi` (LLVM's expansion of a
/// constant exponent and compiler-rt's `__powidf2` alike): compiled with a constant `n`, the
/// loop unrolls into the same products.
pub fn powi_by_squaring(x: f64, n: i32) -> f64 {
    let mut r: Option<f64> = None;
    let mut square = x;
    let mut k = n.unsigned_abs();
    while k != 0 {
        if k & 1 == 1 {
            r = Some(match r {
                Some(r) => r * square,
                None => square,
            });
        }
        k >>= 1;
        if k != 0 {
            square *= square;
        }
    }
    let r = r.unwrap_or(1.0);
    if n < 0 {
        1.0 / r
    } else {
        r
    }
}
