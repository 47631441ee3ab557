//! Which vector instructions the step runs with.
//!
//! The kernel is compiled for its target's baseline (on x86_64: SSE2, two `f64` lanes). On
//! x86_64 it carries two more copies of the step, compiled for AVX2 (four `f64` lanes) and
//! for AVX-512 (F, VL, DQ, BW, CD: eight lanes), of which a world uses the widest the
//! processor and the operating system support ([`Isa::best`], checked once, when the world is
//! built). The copies do the same IEEE operations in the same
//! order — the compiler never contracts `a·b + c` into a fused multiply-add, the square roots
//! are correctly rounded in both, and every sum is taken in a fixed order — so the results are
//! **bit-identical**: the choice changes the speed only (a test steps the same world with each
//! and compares the state's checksum; `tests/cortex-m/run.sh` compares each with a
//! Cortex-M4F).

/// An instruction set the step can run with.
#[non_exhaustive]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// What the target was compiled for (x86_64: SSE2; the default of `cargo build`).
    Baseline,
    /// x86_64 with AVX2 (run-time detected; the same results as [`Isa::Baseline`]).
    Avx2,
    /// x86_64 with AVX-512 F, VL, DQ, BW and CD, the x86-64-v4 level (run-time detected; the
    /// same results as [`Isa::Baseline`]).
    Avx512,
}

impl Isa {
    /// The fastest instruction set this machine supports.
    pub fn best() -> Self {
        if Self::Avx512.available() {
            Self::Avx512
        } else if Self::Avx2.available() {
            Self::Avx2
        } else {
            Self::Baseline
        }
    }

    /// Whether this machine can run it.
    pub fn available(self) -> bool {
        match self {
            Self::Baseline => true,
            Self::Avx2 => features().is_some_and(avx2),
            Self::Avx512 => features().is_some_and(|f| avx2(f) && avx512(f)),
        }
    }

    /// Its name: `"baseline"`, `"avx2"` or `"avx512"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
        }
    }

    /// Every instruction set, narrowest first.
    pub const ALL: [Isa; 3] = [Isa::Baseline, Isa::Avx2, Isa::Avx512];
}

/// What CPUID and XCR0 report for the checks below: CPUID.1:ECX, XCR0 (the register state
/// the operating system saves) and CPUID.(7,0):EBX; `None` where the processor lacks leaf 7 or
/// the operating system has not enabled XSAVE (then no AVX state is saved at all).
#[cfg(all(target_arch = "x86_64", not(miri)))]
fn features() -> Option<(u32, u64, u32)> {
    use core::arch::x86_64::{__cpuid, __cpuid_count, _xgetbv};
    const OSXSAVE: u32 = 1 << 27;
    let ecx1 = __cpuid(1).ecx;
    if __cpuid(0).eax < 7 || ecx1 & OSXSAVE == 0 {
        return None;
    }
    // SAFETY: `xgetbv` needs XSAVE enabled by the operating system, which is what
    // CPUID.1:ECX.OSXSAVE (bit 27, tested just above) reports.
    #[allow(unsafe_code)]
    let xcr0 = unsafe { _xgetbv(0) };
    Some((ecx1, xcr0, __cpuid_count(7, 0).ebx))
}

/// `None` where there is no CPUID to read (other targets, and Miri, which runs no vector
/// copy of the step).
#[cfg(not(all(target_arch = "x86_64", not(miri))))]
fn features() -> Option<(u32, u64, u32)> {
    None
}

/// From [`features`]: the processor has AVX and AVX2 and the operating system saves the YMM
/// registers (without that, AVX instructions fault even where the processor has them).
fn avx2((ecx1, xcr0, ebx7): (u32, u64, u32)) -> bool {
    const AVX: u32 = 1 << 28;
    const XMM_YMM: u64 = 0b110;
    const AVX2: u32 = 1 << 5;
    ecx1 & AVX != 0 && xcr0 & XMM_YMM == XMM_YMM && ebx7 & AVX2 != 0
}

/// From [`features`]: the processor has AVX-512 F, DQ, CD, BW and VL and the operating system
/// saves the opmask and ZMM registers (XCR0 bits 5–7) as well as XMM and YMM.
fn avx512((_, xcr0, ebx7): (u32, u64, u32)) -> bool {
    const STATE: u64 = 0b1110_0110;
    const F_DQ_CD_BW_VL: u32 = (1 << 16) | (1 << 17) | (1 << 28) | (1 << 30) | (1 << 31);
    xcr0 & STATE == STATE && ebx7 & F_DQ_CD_BW_VL == F_DQ_CD_BW_VL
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
        assert_eq!(Isa::Avx512.name(), "avx512");
        // a wider set implies the narrower ones, so `best` is the widest available
        for (k, isa) in Isa::ALL.iter().enumerate() {
            if isa.available() {
                assert!(Isa::ALL[..k].iter().all(|n| n.available()), "{isa:?}");
            }
        }
        assert!(Isa::ALL.iter().rev().find(|i| i.available()) == Some(&Isa::best()));
    }

    #[test]
    fn the_checks_need_both_the_instructions_and_the_saved_registers() {
        const AVX: u32 = 1 << 28;
        const AVX2: u32 = 1 << 5;
        const V4: u32 = (1 << 16) | (1 << 17) | (1 << 28) | (1 << 30) | (1 << 31);
        // (CPUID.1:ECX, XCR0, CPUID.(7,0):EBX) → (AVX2 usable, AVX-512 usable)
        let cases = [
            ((AVX, 0b110, AVX2), (true, false)),
            ((AVX, 0b010, AVX2), (false, false)),
            ((0, 0b110, AVX2), (false, false)),
            ((AVX, 0b1110_0110, AVX2 | V4), (true, true)),
            ((AVX, 0b0110_0110, AVX2 | V4), (true, false)),
            ((AVX, 0b1110_0110, AVX2 | (V4 & !(1 << 30))), (true, false)),
        ];
        for (f, (a2, a512)) in cases {
            assert_eq!((avx2(f), avx512(f)), (a2, a512), "{f:?}");
        }
    }
}
