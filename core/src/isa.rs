//! Which vector instructions the step runs with.
//!
//! The kernel is compiled for its target's baseline (on x86_64: SSE2, two `f64` lanes). On
//! x86_64 it carries a second copy of the step compiled for AVX2 (four `f64` lanes), which a
//! world uses when the processor and the operating system support it ([`Isa::best`], checked
//! once, when the world is built). The two copies do the same IEEE operations in the same
//! order — the compiler never contracts `a·b + c` into a fused multiply-add, the square roots
//! are correctly rounded in both, and every sum is taken in a fixed order — so the results are
//! **bit-identical**: the choice changes the speed only (a test steps the same world with both
//! and compares the state's checksum; `tests/cortex-m/run.sh` compares both with a
//! Cortex-M4F).

/// An instruction set the step can run with.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// What the target was compiled for (x86_64: SSE2; the default of `cargo build`).
    Baseline,
    /// x86_64 with AVX2 (run-time detected; the same results as [`Isa::Baseline`]).
    Avx2,
}

impl Isa {
    /// The fastest instruction set this machine supports.
    pub fn best() -> Self {
        if Self::Avx2.available() {
            Self::Avx2
        } else {
            Self::Baseline
        }
    }

    /// Whether this machine can run it.
    pub fn available(self) -> bool {
        match self {
            Self::Baseline => true,
            Self::Avx2 => avx2_available(),
        }
    }

    /// Its name: `"baseline"` or `"avx2"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Avx2 => "avx2",
        }
    }
}

/// CPUID and XCR0: the processor has AVX and AVX2 and the operating system saves the YMM
/// registers (without that, AVX instructions fault even where the processor has them).
#[cfg(all(target_arch = "x86_64", not(miri)))]
fn avx2_available() -> bool {
    use core::arch::x86_64::{__cpuid, __cpuid_count, _xgetbv};
    const OSXSAVE_AVX: u32 = (1 << 27) | (1 << 28);
    const XMM_YMM: u64 = 0b110;
    const AVX2: u32 = 1 << 5;
    if __cpuid(0).eax < 7 || __cpuid(1).ecx & OSXSAVE_AVX != OSXSAVE_AVX {
        return false;
    }
    // SAFETY: `xgetbv` needs XSAVE enabled by the operating system, which is what
    // CPUID.1:ECX.OSXSAVE (bit 27, tested just above) reports.
    #[allow(unsafe_code)]
    let xcr0 = unsafe { _xgetbv(0) };
    xcr0 & XMM_YMM == XMM_YMM && __cpuid_count(7, 0).ebx & AVX2 != 0
}

#[cfg(not(all(target_arch = "x86_64", not(miri))))]
fn avx2_available() -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_baseline_is_always_available_and_best_is_available() {
        assert!(Isa::Baseline.available());
        assert!(Isa::best().available());
        assert_eq!(Isa::Baseline.name(), "baseline");
        assert_eq!(Isa::Avx2.name(), "avx2");
    }
}
