//! A cell driven step by step: a world built from a scene (its packing, material and numerics)
//! or from a snapshot of one, deformed call by call under a velocity gradient with chosen
//! stress components held by the servo, and read between calls — the stress, every measure,
//! the homogenised contact stiffness, the particles. This is what a script, or a finite element
//! code using the cell as its constitutive law at a Gauss point, drives (`dimdem.Cell` in
//! Python).
//!
//! - Chunking does not change the bits: a loading given again is not set again (the servo
//!   keeps its state), so ten calls of 100 steps are one call of 1,000.
//! - [`Cell::snapshot`] is the cell's whole state as bytes in the checkpoint format (the scene,
//!   what it was resolved with, the kernel's words); [`Cell::restore`] continues from them bit
//!   for bit, in this process or another.
//! - A refused step leaves the cell at its last good state and returns the kernel's reason.
//! - The world lives on a thread of its own ([`thread`]): the kernel builds worlds only in
//!   memory its caller provides, and allocates nothing.
//!
//! Units are the kernel's: lengths L0, time T0, stresses E (compression positive).

mod driven;
mod loading;
mod thread;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use dimdem_core::{Damping, Measures};

pub use loading::{Loading, Until, COMPONENT_NAMES};

use crate::checkpoint::{self, Header};
use crate::error::{Error, InputError};
use crate::run::{build_cell_world, prepare, Job, Resume};
use crate::scene::Scene;
use crate::shim::{Counts, Shim};
use crate::view::View;

pub(crate) use thread::{spawn as spawn_world, WorldThread};

/// A cell, its world (on its thread) and the scene it was built with.
pub struct Cell {
    job: Job,
    world: WorldThread,
    stop: Arc<AtomicBool>,
}

impl std::fmt::Debug for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (len, steps) = self.with_view(|v| (v.len(), v.steps()));
        f.debug_struct("Cell")
            .field("scene", &self.job.scene.source)
            .field("particles", &len)
            .field("steps", &steps)
            .finish_non_exhaustive()
    }
}

impl Cell {
    /// The cell of `scene`'s packing (generated or read), prepared as a run's first step is
    /// (overlaps, the starting step checked against the bound); no stage is run.
    pub fn new(scene: Scene) -> Result<Self, InputError> {
        Self::of_job(prepare(scene)?)
    }

    /// The cell of a prepared job or of a checkpoint's ([`crate::run::resume`]); the damping
    /// is the scene's (`[numerics] damping_ratio`, in the job's parameters).
    pub fn of_job(job: Job) -> Result<Self, InputError> {
        let events = job.resume.as_ref().map(|r| r.header.events.clone()).unwrap_or_default();
        let (world, job) = build_cell_world(job, Shim { counts: events, messages: Vec::new() })?;
        Ok(Self { job, world, stop: Arc::default() })
    }

    /// The cell a snapshot holds (the bytes of [`Self::snapshot`], or of a checkpoint file),
    /// `name` naming them in messages.
    pub fn restore(bytes: &[u8], name: &str) -> Result<Self, InputError> {
        let (header, words) = checkpoint::from_bytes(bytes, name)?;
        let resume = Resume { header, words, history: String::new(), dir: std::path::PathBuf::from(".") };
        Self::of_job(crate::run::job_of(resume)?)
    }

    /// The cell's whole state as bytes, in the checkpoint format.
    pub fn snapshot(&mut self) -> Vec<u8> {
        let (words, len, counts) = self.world.with(|w, s| (w.save(), w.len(), s.counts.clone()));
        checkpoint::to_bytes(&Header::of_job(&self.job, len, counts), &words)
    }

    /// Deforms the cell as `loading` asks; returns the steps taken. A bad loading is refused
    /// before any step; a refused step stops the call at the last good state
    /// ([`Error::Cell`]); the [`Self::stop_flag`] set stops it after its current step
    /// ([`Error::Interrupted`], the flag cleared), the cell as that step left it.
    pub fn deform(&mut self, loading: &Loading) -> Result<u64, Error> {
        let until = loading.checked_until()?;
        let control = loading.control(self.dt())?;
        let stop = self.stop.clone();
        self.world.with(move |w, shim| {
            if w.control() != control {
                w.set_control(control).map_err(|e| InputError::at("cell", None, None, e))?;
            }
            let (start, t0) = (w.steps(), w.time());
            loop {
                let done = match until {
                    Until::Steps(n) => w.steps() - start >= n,
                    Until::Duration(d) => w.time() - t0 >= d,
                };
                if done {
                    return Ok(w.steps() - start);
                }
                if stop.swap(false, Ordering::Relaxed) {
                    return Err(Error::Interrupted { checkpoint: None, resume: None });
                }
                if let Err(error) = w.step(shim) {
                    return Err(Error::Cell { step: w.steps(), error });
                }
                shim.margin(w.dt_over_dt_crit());
                shim.step_taken(w.dt_prev());
            }
        })
    }

    /// The flag that stops a [`Self::deform`] in progress after its current step, set from any
    /// thread (Ctrl-C in Python).
    pub fn stop_flag(&self) -> Arc<AtomicBool> {
        self.stop.clone()
    }

    /// The damping ratio ξ of the steps to come (global mass damping α̃ = 2·ω̃_max·ξ, the
    /// paper's; the scene's `damping_ratio` when the cell was built).
    pub fn set_damping_ratio(&mut self, xi: f64) -> Result<(), InputError> {
        let rotations = self.job.resolved.params.damp_rotations;
        self.world
            .with(move |w, _| w.set_damping(Damping::Ratio(xi), rotations))
            .map_err(|e| InputError::at("cell", None, Some("`damping_ratio`".into()), e))
    }

    /// Cundall's local damping α_l of the steps to come (0 <= α_l < 1; the scene's
    /// `local_damping` when the cell was built, 0 by default): every force and torque
    /// component reduced by α_l·|F|·sgn(v) (core `local_damping`).
    pub fn set_local_damping(&mut self, alpha: f64) -> Result<(), InputError> {
        self.world
            .with(move |w, _| w.set_local_damping(alpha))
            .map_err(|e| InputError::at("cell", None, Some("`local_damping`".into()), e))
    }

    /// The restitution e of the contact dashpots of the steps to come (0 < e <= 1, 1: none;
    /// the scene's `[material] restitution` when the cell was built): the Tsuji et al. (1992)
    /// dashpots of core `dashpot`, as LIGGGHTS's `model hertz` and Yade's
    /// `MindlinPhys(en = e)`. The contacts are evaluated afresh before the next step.
    pub fn set_restitution(&mut self, e: f64) -> Result<(), InputError> {
        self.world
            .with(move |w, _| w.set_restitution(e))
            .map_err(|e| InputError::at("cell", None, Some("`restitution`".into()), e))
    }

    /// Strains (ε_a, ε_v, γ and the deformation gradient of the measures) counted from here.
    pub fn reset_strain(&mut self) {
        self.world.with(|w, _| w.reset_strain_reference());
    }

    /// What `f` reads of the world.
    pub fn with_view<T: Send + 'static>(&self, f: impl FnOnce(&dyn View) -> T + Send + 'static) -> T {
        self.world.with(move |w, _| f(w.view()))
    }

    /// Every measure of the present state.
    pub fn measure(&self) -> Measures {
        self.with_view(|v| v.measure())
    }

    /// The homogenised contact stiffness (6×6, Voigt order xx, yy, zz, yz, xz, xy, engineering
    /// shear strains; units of E) of the present contacts: [`dimdem_core::stiffness`].
    pub fn tangent(&self) -> [[f64; 6]; 6] {
        self.with_view(|v| v.contact_stiffness())
    }

    /// Δt̃ of the next step.
    pub fn dt(&self) -> f64 {
        self.world.with(|w, _| w.dt())
    }

    /// The kernel's events counted so far.
    pub fn counts(&self) -> Counts {
        self.world.with(|_, s| s.counts.clone())
    }

    /// The warnings of the steps so far (stability margin, the paper's bound no longer safe),
    /// taken out.
    pub fn take_warnings(&mut self) -> Vec<String> {
        self.world.with(|_, s| std::mem::take(&mut s.messages))
    }

    /// The scene the cell was built with.
    pub fn scene(&self) -> &Scene {
        &self.job.scene
    }
}
