//! The kernel a job runs on: the world type for its precision, square-root backend, size and
//! rolling resistance, picked once ([`OnKernel`]: run it, or build a step-by-step cell's
//! world), and the thread the run steps in.

use core::marker::PhantomData;
#[cfg(not(fuzzing))]
use dimdem_core::Micromath;

use dimdem_core::{Backend, Libm, Real};

use crate::cell::{spawn_world, WorldThread};
use crate::error::InputError;
use crate::resolve::Resolved;
use crate::scene::{Math, Precision};
use crate::shim::Shim;

use super::{simulate, Failure, Job, Outcome, Reporter, Sink};

/// Particle capacities the host is compiled for (runs, cells and the benchmark); the pair
/// capacity is [`PAIRS_PER_PARTICLE`] per particle. A world's memory is fixed by its capacity,
/// and a step costs what its particles cost, not its capacity: a run takes the smallest that
/// holds it, at most 16× its particles' memory (6.5 MB at f64 for 1,025 spheres). Each capacity
/// is a compiled kernel per precision, backend and rolling history, so there are few.
pub const CAPACITIES: [usize; 3] = [1024, 16384, 131072];

/// Pair slots per particle slot.
pub const PAIRS_PER_PARTICLE: usize = 8;

/// Stack of the run thread: the same whatever the capacity (the world lives on the heap).
pub const RUN_STACK: usize = 1 << 20;

/// What a run is handed besides its job: the sinks and the reporter.
pub(super) type Attached<'a, 'b> = (&'a mut [&'b mut dyn Sink], &'a mut dyn Reporter);

/// What is done with the world type a job asks for, once it is known.
trait OnKernel {
    /// what doing it gives
    type Out;
    /// does it on `World<R, N, P, B, PR>`
    fn on<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(self) -> Self::Out;
}

/// A run of a job.
struct Simulate<'j, 'a, 'b> {
    job: &'j Job,
    attached: Attached<'a, 'b>,
}

impl OnKernel for Simulate<'_, '_, '_> {
    type Out = Result<Outcome, Failure>;
    fn on<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(self) -> Self::Out {
        simulate::simulate::<R, N, P, B, PR>(self.job, self.attached)
    }
}

/// The world of a step-by-step cell, on its thread.
struct BuildCell {
    job: Job,
    shim: Shim,
}

impl OnKernel for BuildCell {
    type Out = Result<(WorldThread, Job), InputError>;
    fn on<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(self) -> Self::Out {
        spawn_world::<R, N, P, B, PR>(self.job, self.shim)
    }
}

/// Runs `job` on the kernel its scene asks for, in a thread of its own (the world is on the heap;
/// the thread keeps the driver's frames off the caller's stack, whatever it is).
pub(super) fn run_on_kernel(job: Job, attached: Attached<'_, '_>) -> Result<Outcome, Failure> {
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("dimdem-run".into())
            .stack_size(RUN_STACK)
            .spawn_scoped(s, move || on_kernel(&job.resolved, count(&job), Simulate { job: &job, attached })?)
            .map_err(|e| Failure::from(InputError::new(format!("cannot start the run thread: {e}"))))?
            .join()
            .unwrap_or_else(|_| Err(InputError::new("the run thread panicked").into()))
    })
}

/// The world of a step-by-step cell for `job` (its particles, or its checkpoint's state), on a
/// thread of its own ([`crate::cell`]), its events counted from `shim`; `job` is given back
/// without its particles.
pub(crate) fn build_cell_world(job: Job, shim: Shim) -> Result<(WorldThread, Job), InputError> {
    let (resolved, n) = (job.resolved.clone(), count(&job));
    on_kernel(&resolved, n, BuildCell { job, shim })?
}

/// The particles of `job`'s world: its own, or its checkpoint's.
fn count(job: &Job) -> usize {
    job.resume.as_ref().map_or(job.particles.len(), |r| r.header.count)
}

/// `k` done on the kernel of the resolved scene's precision, square-root backend and rolling resistance,
/// sized for `n` particles.
fn on_kernel<K: OnKernel>(res: &Resolved, n: usize, k: K) -> Result<K::Out, InputError> {
    match (res.precision, res.math) {
        (Precision::F64, Math::Libm) => by_size::<f64, Libm, K>(res, n, k),
        #[cfg(not(fuzzing))]
        (Precision::F32, Math::Libm) => by_size::<f32, Libm, K>(res, n, k),
        #[cfg(not(fuzzing))]
        (Precision::F32, Math::Micromath) => by_size::<f32, Micromath, K>(res, n, k),
        // the fuzz targets (sanitizers, coverage) run no world through the host: their build
        // keeps one kernel, the f64 one of the first capacity
        #[cfg(fuzzing)]
        (Precision::F32, _) => Err(InputError::new("the f32 kernels are left out of fuzz builds")),
        // the scene's checks refuse it; a typed error all the same
        (Precision::F64, Math::Micromath) => Err(InputError::new("math = \"micromath\" needs precision = \"f32\"")),
    }
}

fn by_size<R: Real, B: Backend<R>, K: OnKernel>(res: &Resolved, n: usize, k: K) -> Result<K::Out, InputError> {
    let rolling = res.params.material.has_rolling_resistance();
    by_capacity(n, WithRolling::<R, B, K> { rolling, k, of: PhantomData }).ok_or_else(|| {
        let msg = format!("{n} particles exceed the largest capacity {LARGEST}{LARGEST_NOTE}");
        InputError::at(&res.source, None, None, msg)
    })
}

/// What is done with a world of `N` particle and `P` pair slots, once the size is known (a run's
/// kernel, or the benchmark's).
pub(crate) trait OnSize {
    /// what doing it gives
    type Out;
    /// does it on a world of capacity `N`, `P`
    fn on<const N: usize, const P: usize>(self) -> Self::Out;
}

/// `s` done on the smallest capacity of [`CAPACITIES`] that holds `n` particles, with
/// [`PAIRS_PER_PARTICLE`] pair slots per particle slot; `None` above the largest this build
/// holds ([`LARGEST`]).
pub(crate) fn by_capacity<S: OnSize>(n: usize, s: S) -> Option<S::Out> {
    const C: [usize; 3] = CAPACITIES;
    if n <= C[0] {
        Some(s.on::<{ C[0] }, { C[0] * PAIRS_PER_PARTICLE }>())
    } else {
        larger(n, s)
    }
}

/// The largest capacity this build holds: all of [`CAPACITIES`] in an optimised build without
/// debug assertions (`--release`, and `pip install ./python`); in a build with them (the test
/// profile, `cargo build`) the first two, which hold every scene of the tests (the benchmark's
/// 4,096 spheres the largest); in the host's own unit tests and the fuzz targets (sanitizers
/// and coverage), which run no world above the first, the first. Each capacity left out is a
/// sixth of the kernel code to compile; the one left out of the test profile is the same
/// generic code at a larger `N`.
pub const LARGEST: usize = if cfg!(any(test, fuzzing)) {
    CAPACITIES[0]
} else if cfg!(debug_assertions) {
    CAPACITIES[1]
} else {
    CAPACITIES[2]
};

/// What a refusal beyond [`LARGEST`] adds: where the larger capacity is, if this build left it
/// out. (A const cannot format: the figure is written out, and checked against
/// [`CAPACITIES`] when this compiles.)
pub const LARGEST_NOTE: &str = if LARGEST < CAPACITIES[2] {
    " of this build (it has debug assertions; a --release build holds 131072)"
} else {
    ""
};
const _: () = assert!(CAPACITIES[2] == 131_072, "LARGEST_NOTE names the largest capacity");

/// The capacities above the first that this build holds ([`LARGEST`]).
#[cfg(not(any(test, fuzzing)))]
fn larger<S: OnSize>(n: usize, s: S) -> Option<S::Out> {
    const C: [usize; 3] = CAPACITIES;
    if n <= C[1] {
        Some(s.on::<{ C[1] }, { C[1] * PAIRS_PER_PARTICLE }>())
    } else {
        largest(n, s)
    }
}

#[cfg(not(any(test, fuzzing, debug_assertions)))]
fn largest<S: OnSize>(n: usize, s: S) -> Option<S::Out> {
    const C: [usize; 3] = CAPACITIES;
    if n <= C[2] {
        Some(s.on::<{ C[2] }, { C[2] * PAIRS_PER_PARTICLE }>())
    } else {
        None
    }
}

#[cfg(all(debug_assertions, not(any(test, fuzzing))))]
fn largest<S: OnSize>(_n: usize, _s: S) -> Option<S::Out> {
    None
}

#[cfg(any(test, fuzzing))]
fn larger<S: OnSize>(_n: usize, _s: S) -> Option<S::Out> {
    None
}

/// `k` on a world with room for the pairs' rolling histories only when the material has
/// rolling resistance (`PR` = `P`; otherwise nothing is stored for it).
struct WithRolling<R, B, K> {
    rolling: bool,
    k: K,
    of: PhantomData<fn() -> (R, B)>,
}

impl<R: Real, B: Backend<R>, K: OnKernel> OnSize for WithRolling<R, B, K> {
    type Out = K::Out;
    fn on<const N: usize, const P: usize>(self) -> K::Out {
        if self.rolling {
            self.k.on::<R, N, P, B, P>()
        } else {
            self.k.on::<R, N, P, B, 0>()
        }
    }
}
