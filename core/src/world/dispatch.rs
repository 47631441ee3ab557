//! Which compiled copy of the step runs: the baseline, or the same body compiled for AVX2 or
//! AVX-512 where the processor and the operating system have them (bit-identical results).

use crate::isa::Isa;
use crate::{Backend, ConfigError, Observer, Real, StepError};

use super::World;

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> World<R, N, P, B, PR> {
    /// One step of Δt̃, reporting events to `obs`. On `Err`, nothing changed.
    ///
    /// Runs the copy of the step compiled for [`Self::isa`]; the results do not depend on it.
    ///
    /// Never inlined: it is called once per step, and keeping it a symbol of its own lets a
    /// profiler, and the link proof of `tests/no-alloc`, find the step whatever the optimiser
    /// decides about its callers.
    #[inline(never)]
    pub fn step_with<O: Observer>(&mut self, obs: &mut O) -> Result<(), StepError> {
        // SAFETY (both calls): `isa` is `Avx2` or `Avx512` only where `Isa::available()` found
        // those instructions on this processor and their registers saved by the operating
        // system: `new_in_place` and `set_isa`, the only writers of the field, both check it.
        #[cfg(target_arch = "x86_64")]
        match self.isa {
            #[allow(unsafe_code)]
            Isa::Avx2 => return unsafe { self.step_avx2(obs) },
            #[allow(unsafe_code)]
            Isa::Avx512 => return unsafe { self.step_avx512(obs) },
            Isa::Baseline => {}
        }
        self.step_body(obs)
    }

    /// [`Self::step_body`] compiled for AVX-512 (the x86-64-v4 set).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,avx512vl,avx512dq,avx512bw,avx512cd")]
    #[inline(never)]
    fn step_avx512<O: Observer>(&mut self, obs: &mut O) -> Result<(), StepError> {
        self.step_body(obs)
    }

    /// [`Self::step_body`] compiled for AVX2 (everything it calls on the hot path is inlined
    /// into it, so all of it is).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    fn step_avx2<O: Observer>(&mut self, obs: &mut O) -> Result<(), StepError> {
        self.step_body(obs)
    }

    /// The instruction set the step runs with (by default [`Isa::best`] of this machine).
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Chooses the instruction set of the step; refuses one this machine lacks. The results
    /// are bit-identical either way: this is for measuring and for checking that claim.
    pub fn set_isa(&mut self, isa: Isa) -> Result<(), ConfigError> {
        if !isa.available() {
            return Err(ConfigError::Unsupported { name: "isa", value: isa.name() });
        }
        self.isa = isa;
        Ok(())
    }
}
