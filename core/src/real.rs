//! The floating-point precision of the kernel: `f64` (default) or `f32`.
//!
//! Everything the kernel stores per particle and per contact is a [`Real`]; the periodic
//! cell, the servo and the cumulative energy terms are always kept in `f64` (three numbers
//! per axis and a few sums: their cost is nil and an `f32` log strain accumulated over
//! 10⁵ steps would be meaningless).

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A floating-point type the kernel can run in. Implemented for `f32` and `f64`.
///
/// Only the operations that IEEE 754 rounds exactly are used through this trait
/// (`+ − × ÷`, comparisons, conversions), so results depend only on the precision,
/// never on the target. Square roots go through [`crate::Backend`].
pub trait Real:
    Copy
    + Default
    + PartialEq
    + PartialOrd
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Send
    + Sync
    + crate::math::ExactSqrt
    + 'static
{
    /// 0
    const ZERO: Self;
    /// 1
    const ONE: Self;
    /// ½
    const HALF: Self;
    /// 2
    const TWO: Self;
    /// Size in bytes.
    const BYTES: usize;
    /// Name as written in scene files: `"f64"` or `"f32"`.
    const NAME: &'static str;
    /// Nearest value of this precision to `x` (round to nearest even).
    fn from_f64(x: f64) -> Self;
    /// Exact widening to `f64`.
    fn to_f64(self) -> f64;
    /// `true` unless NaN or ±∞.
    fn is_finite(self) -> bool;
    /// The IEEE bit pattern, widened to 64 bits (for checksums of state).
    fn to_bits_u64(self) -> u64;
    /// Inverse of [`Real::to_bits_u64`] (the upper bits are ignored for `f32`).
    fn from_bits_u64(bits: u64) -> Self;
    /// |x|
    #[inline(always)]
    fn abs(self) -> Self {
        if self < Self::ZERO {
            -self
        } else {
            self
        }
    }
    /// The larger of two values (the first when they compare equal or one is NaN).
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        if other > self {
            other
        } else {
            self
        }
    }
    /// The smaller of two values (the first when they compare equal or one is NaN).
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        if other < self {
            other
        } else {
            self
        }
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const HALF: Self = 0.5;
    const TWO: Self = 2.0;
    const BYTES: usize = 8;
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn to_bits_u64(self) -> u64 {
        self.to_bits()
    }
    #[inline(always)]
    fn from_bits_u64(bits: u64) -> Self {
        f64::from_bits(bits)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const HALF: Self = 0.5;
    const TWO: Self = 2.0;
    const BYTES: usize = 4;
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    #[inline(always)]
    fn to_bits_u64(self) -> u64 {
        u64::from(self.to_bits())
    }
    #[inline(always)]
    fn from_bits_u64(bits: u64) -> Self {
        f32::from_bits(bits as u32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_round_to_nearest() {
        assert_eq!(<f32 as Real>::from_f64(0.1), 0.1f32);
        assert_eq!(<f64 as Real>::from_f64(0.1), 0.1f64);
        assert_eq!(Real::to_f64(0.1f32), f64::from(0.1f32));
    }

    #[test]
    fn min_max_abs() {
        let cases: [(f64, f64, f64, f64); 3] = [(1.0, 2.0, 1.0, 2.0), (-3.0, 2.0, -3.0, 2.0), (0.0, -0.0, 0.0, 0.0)];
        for (a, b, mn, mx) in cases {
            assert_eq!(Real::min(a, b), mn);
            assert_eq!(Real::max(a, b), mx);
        }
        assert_eq!(Real::abs(-2.5f64), 2.5);
        assert_eq!(Real::abs(2.5f32), 2.5);
    }
}
