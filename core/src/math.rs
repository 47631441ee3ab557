//! The math backend: the one place where the kernel picks `libm` or `micromath`.
//!
//! The step needs a single transcendental operation per contact and per particle: the square
//! root (the centre distance `|d|` and the Hertz factor `√(R*·δ)`). [`Libm`] computes it
//! correctly rounded (IEEE 754 requires `sqrt` to be exact to the last bit, so `libm` and a
//! hardware square root give the same bits on every target: this is what the determinism
//! promise rests on). [`Micromath`] uses micromath's bit-trick approximation, which is about
//! 5 % off at worst; it exists so that its speed can be charted against what it costs in
//! accuracy, and is never the default. It is `f32` only.
//!
//! The periodic cell's exponential update always uses `libm::exp` in `f64`, whatever the
//! backend (three calls per step).

use crate::Real;

/// A square-root provider for precision `R`.
pub trait Backend<R: Real>: 'static {
    /// Name as written in scene files: `"libm"` or `"micromath"`.
    const NAME: &'static str;
    /// √x for x ≥ 0 (x is never negative in the kernel).
    fn sqrt(x: R) -> R;
}

/// Correctly rounded square root from `libm` (exact; the default).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Libm;

/// micromath's approximate square root (`f32` only, ≈ 5 % maximum relative error).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Micromath;

impl Backend<f64> for Libm {
    const NAME: &'static str = "libm";
    #[inline(always)]
    fn sqrt(x: f64) -> f64 {
        libm::sqrt(x)
    }
}

impl Backend<f32> for Libm {
    const NAME: &'static str = "libm";
    #[inline(always)]
    fn sqrt(x: f32) -> f32 {
        libm::sqrtf(x)
    }
}

impl Backend<f32> for Micromath {
    const NAME: &'static str = "micromath";
    #[inline(always)]
    fn sqrt(x: f32) -> f32 {
        micromath::F32(x).sqrt().0
    }
}

/// The correctly rounded square root of the precision itself (libm's `sqrt`/`sqrtf`), used
/// for geometry (centre distances) whatever the backend. A supertrait of [`Real`].
pub trait ExactSqrt {
    /// √x, correctly rounded.
    fn sqrt_exact(self) -> Self;
}

impl ExactSqrt for f64 {
    #[inline(always)]
    fn sqrt_exact(self) -> Self {
        libm::sqrt(self)
    }
}

impl ExactSqrt for f32 {
    #[inline(always)]
    fn sqrt_exact(self) -> Self {
        libm::sqrtf(self)
    }
}

/// e^x in `f64` (used for the cell's log-strain update only).
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// ln x in `f64` (log strains).
#[inline]
pub(crate) fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// √x in `f64`, correctly rounded (measurements and the servo, outside the hot loop).
#[inline]
pub(crate) fn sqrt64(x: f64) -> f64 {
    libm::sqrt(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn libm_sqrt_is_correctly_rounded() {
        // Squares of representable values come back exactly.
        for x in [0.0f64, 1.0, 2.0, 0.5, 1e-8, 3.0e5] {
            assert_eq!(<Libm as Backend<f64>>::sqrt(x * x), x);
        }
        for x in [0.0f32, 1.0, 2.0, 0.5, 1e-4, 3.0e3] {
            assert_eq!(<Libm as Backend<f32>>::sqrt(x * x), x);
        }
    }

    #[test]
    fn micromath_sqrt_within_its_documented_error() {
        // micromath documents a deviation of ~5 %; its bit trick is piecewise linear in the
        // mantissa, worst (≈ 6.1 %) just below even powers of two. Check 7 % everywhere.
        let mut x = 1e-6f32;
        while x < 1e6 {
            let a = <Micromath as Backend<f32>>::sqrt(x);
            let e = libm::sqrtf(x);
            assert!(((a - e) / e).abs() < 0.07, "x = {x}: {a} vs {e}");
            x *= 1.37;
        }
    }
}
