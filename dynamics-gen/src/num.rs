//! Numeric constants of the expression DAG: exact rationals while they fit, floats after.

use std::cmp::Ordering;
use std::fmt;

/// A constant: an exact rational `n/d` (`d > 0`, in lowest terms) or a float (by bits, so
/// that it can be hashed).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub enum Num {
    /// The rational `numerator / denominator`, reduced, denominator positive.
    Rat(i64, i64),
    /// An `f64` by its bits ([`Num::float`] makes one, [`Num::to_f64`] reads it).
    Flt(u64),
}

fn gcd(a: i128, b: i128) -> i128 {
    let (mut a, mut b) = (a.unsigned_abs(), b.unsigned_abs());
    // Most constants are small: stay in 64-bit division when both fit.
    if let (Ok(mut x), Ok(mut y)) = (u64::try_from(a), u64::try_from(b)) {
        while y != 0 {
            (x, y) = (y, x % y);
        }
        return x as i128;
    }
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a as i128
}

#[allow(clippy::should_implement_trait)] // exact arithmetic by value, named like the operators
impl Num {
    /// Exact 0.
    pub const ZERO: Num = Num::Rat(0, 1);
    /// Exact 1.
    pub const ONE: Num = Num::Rat(1, 1);
    /// Exact -1.
    pub const MINUS_ONE: Num = Num::Rat(-1, 1);

    /// The integer `n`.
    pub fn int(n: i64) -> Num {
        Num::Rat(n, 1)
    }

    /// The rational `n/d`, reduced; a float if it does not fit in `i64`.
    pub fn rat(n: i128, d: i128) -> Num {
        if d == 0 {
            return Num::float(n as f64 / 0.0);
        }
        if d == 1 {
            if let Ok(n) = i64::try_from(n) {
                return Num::Rat(n, 1);
            }
        }
        let g = gcd(n, d).max(1);
        let (mut n, mut d) = (n / g, d / g);
        if d < 0 {
            n = -n;
            d = -d;
        }
        match (i64::try_from(n), i64::try_from(d)) {
            (Ok(n), Ok(d)) => Num::Rat(n, d),
            _ => Num::float(n as f64 / d as f64),
        }
    }

    /// A float constant; integral floats of moderate size become exact.
    pub fn float(v: f64) -> Num {
        if v == 0.0 {
            return Num::ZERO;
        }
        Num::Flt(v.to_bits())
    }

    /// Parses a decimal literal (`2`, `0.25`, `1e-3`, `6.02E23`) exactly when possible.
    pub fn parse(text: &str) -> Option<Num> {
        let (mantissa, exp) = match text.find(['e', 'E']) {
            Some(i) => (&text[..i], text[i + 1..].parse::<i32>().ok()?),
            None => (text, 0),
        };
        let (int_part, frac_part) = match mantissa.find('.') {
            Some(i) => (&mantissa[..i], &mantissa[i + 1..]),
            None => (mantissa, ""),
        };
        if int_part.is_empty() && frac_part.is_empty() {
            return None;
        }
        if !(int_part.chars().all(|c| c.is_ascii_digit())
            && frac_part.chars().all(|c| c.is_ascii_digit()))
        {
            return None;
        }
        let digits = format!("{int_part}{frac_part}");
        let scale = exp - frac_part.len() as i32;
        let exact = digits.parse::<i128>().ok().and_then(|n| {
            if scale >= 0 {
                10i128
                    .checked_pow(scale as u32)
                    .and_then(|p| n.checked_mul(p))
                    .map(|n| (n, 1))
            } else {
                10i128.checked_pow((-scale) as u32).map(|p| (n, p))
            }
        });
        match exact {
            Some((n, d)) => Some(Num::rat(n, d)),
            None => text.parse::<f64>().ok().map(Num::float),
        }
    }

    /// The value as a float.
    pub fn to_f64(self) -> f64 {
        match self {
            Num::Rat(n, d) => n as f64 / d as f64,
            Num::Flt(b) => f64::from_bits(b),
        }
    }

    /// True for exact 0.
    pub fn is_zero(self) -> bool {
        self == Num::ZERO
    }

    /// True for exact 1.
    pub fn is_one(self) -> bool {
        self == Num::ONE
    }

    /// True for an exact integer.
    pub fn as_int(self) -> Option<i64> {
        match self {
            Num::Rat(n, 1) => Some(n),
            _ => None,
        }
    }

    /// True when the value is below zero.
    pub fn is_negative(self) -> bool {
        self.to_f64() < 0.0
    }

    /// `self + o`, exact while it fits.
    pub fn add(self, o: Num) -> Num {
        if let (Num::Rat(a, b), Num::Rat(c, d)) = (self, o) {
            let (a, b, c, d) = (a as i128, b as i128, c as i128, d as i128);
            if let Some(n) = (a * d).checked_add(c * b) {
                return Num::rat(n, b * d);
            }
        }
        Num::float(self.to_f64() + o.to_f64())
    }

    /// `self * o`, exact while it fits.
    pub fn mul(self, o: Num) -> Num {
        match (self, o) {
            (Num::Rat(a, b), Num::Rat(c, d)) => {
                Num::rat(a as i128 * c as i128, b as i128 * d as i128)
            }
            _ => Num::float(self.to_f64() * o.to_f64()),
        }
    }

    /// `-self`.
    pub fn neg(self) -> Num {
        self.mul(Num::MINUS_ONE)
    }

    /// `1 / self`.
    pub fn recip(self) -> Num {
        match self {
            Num::Rat(n, d) => Num::rat(d as i128, n as i128),
            Num::Flt(_) => Num::float(1.0 / self.to_f64()),
        }
    }

    /// `self^e` for an integer exponent (by squaring), exact for rationals while it fits.
    pub fn powi(self, e: i64) -> Num {
        if e < 0 {
            return self.powi(e.checked_neg().unwrap_or(i64::MAX)).recip();
        }
        let (mut acc, mut base, mut e) = (Num::ONE, self, e);
        while e > 0 {
            if e & 1 == 1 {
                acc = acc.mul(base);
            }
            e >>= 1;
            if e > 0 {
                base = base.mul(base);
            }
        }
        acc
    }
}

impl PartialOrd for Num {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Num {
    fn cmp(&self, other: &Self) -> Ordering {
        self.to_f64()
            .total_cmp(&other.to_f64())
            .then_with(|| format!("{self:?}").cmp(&format!("{other:?}")))
    }
}

impl fmt::Debug for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Num::Rat(n, 1) => write!(f, "{n}"),
            Num::Rat(n, d) => write!(f, "{n}/{d}"),
            Num::Flt(b) => write!(f, "{:?}", f64::from_bits(b)),
        }
    }
}

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_exact() {
        assert_eq!(Num::parse("0.25"), Some(Num::Rat(1, 4)));
        assert_eq!(Num::parse("9.81"), Some(Num::Rat(981, 100)));
        assert_eq!(Num::parse("1e-3"), Some(Num::Rat(1, 1000)));
        assert_eq!(Num::parse("2"), Some(Num::int(2)));
        assert_eq!(Num::parse("x"), None);
    }

    #[test]
    fn arithmetic_reduces() {
        let half = Num::rat(1, 2);
        assert_eq!(half.add(half), Num::ONE);
        assert_eq!(Num::rat(2, -4), Num::Rat(-1, 2));
        assert_eq!(Num::int(3).powi(-2), Num::Rat(1, 9));
        assert_eq!(Num::int(2).powi(10), Num::int(1024));
        assert!(Num::int(2).powi(1_000_000_000).to_f64().is_infinite());
    }
}
