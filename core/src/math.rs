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
///
/// A backend is a marker type chosen at compile time: it holds nothing, so a world of any
/// backend may be sent to and shared between threads.
pub trait Backend<R: Real>: Send + Sync + 'static {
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
        sqrt_f64(x)
    }
}

impl Backend<f32> for Libm {
    const NAME: &'static str = "libm";
    #[inline(always)]
    fn sqrt(x: f32) -> f32 {
        sqrt_f32(x)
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
        sqrt_f64(self)
    }
}

impl ExactSqrt for f32 {
    #[inline(always)]
    fn sqrt_exact(self) -> Self {
        sqrt_f32(self)
    }
}

// The correctly rounded root. IEEE 754 defines √ exactly, so every implementation below gives
// the same bits; they differ only in what the compiler can do with them. libm's x86 root is an
// `asm!` block: opaque, so a loop calling it cannot be vectorised, and its legacy-SSE encoding
// stalls next to AVX code. The `sqrtsd`/`sqrtss` intrinsics lower to LLVM's `sqrt`, which the
// vectoriser turns into `sqrtpd`/`vsqrtpd` over the lanes of a batch ([`crate::batch`]).

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
#[allow(unsafe_code)]
fn sqrt_f64(x: f64) -> f64 {
    use core::arch::x86_64::{_mm_cvtsd_f64, _mm_set_sd, _mm_sqrt_sd};
    // SAFETY: these intrinsics are `unsafe` only because they need the SSE2 instruction set,
    // which the `cfg` above guarantees at compile time (it is part of the x86_64 baseline);
    // they take and return values, touch no memory and have no other precondition.
    unsafe { _mm_cvtsd_f64(_mm_sqrt_sd(_mm_set_sd(x), _mm_set_sd(x))) }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[inline(always)]
#[allow(unsafe_code)]
fn sqrt_f32(x: f32) -> f32 {
    use core::arch::x86_64::{_mm_cvtss_f32, _mm_set_ss, _mm_sqrt_ss};
    // SAFETY: as for `sqrt_f64`: SSE (part of SSE2) is guaranteed by the `cfg`; no memory is
    // touched.
    unsafe { _mm_cvtss_f32(_mm_sqrt_ss(_mm_set_ss(x))) }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
fn sqrt_f64(x: f64) -> f64 {
    libm::sqrt(x)
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
#[inline(always)]
fn sqrt_f32(x: f32) -> f32 {
    libm::sqrtf(x)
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
    sqrt_f64(x)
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
    fn exact_root_has_the_bits_of_libm() {
        // The hardware root used on x86_64 and libm's must agree bit for bit (the determinism
        // promise across targets): a deterministic sweep over magnitudes, mantissas,
        // subnormals and the edges.
        let mut bits = 0x0000_0000_0000_0001u64;
        for _ in 0..20_000 {
            let x = f64::from_bits(bits & 0x7fef_ffff_ffff_ffff);
            assert_eq!(sqrt_f64(x).to_bits(), libm::sqrt(x).to_bits(), "{x:e}");
            let y = f32::from_bits((bits >> 33) as u32 & 0x7f7f_ffff);
            assert_eq!(sqrt_f32(y).to_bits(), libm::sqrtf(y).to_bits(), "{y:e}");
            bits = bits.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        }
        for x in [0.0f64, f64::MIN_POSITIVE, 5e-324, f64::MAX, 1.0, 2.0, 0.25] {
            assert_eq!(sqrt_f64(x).to_bits(), libm::sqrt(x).to_bits());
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
