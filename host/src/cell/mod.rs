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
//!
//! Units are the kernel's: lengths L0, time T0, stresses E (compression positive).

mod driven;
mod loading;

use dimdem_core::{Damping, Measures};

pub use loading::{Loading, Until, COMPONENT_NAMES};

use crate::checkpoint::{self, Header};
use crate::error::{Error, InputError};
use crate::run::{build_cell_world, prepare, Job, Resume};
use crate::scene::Scene;
use crate::shim::{Counts, Shim};
use crate::view::View;

use driven::Driven;
pub(crate) use driven::Driven as CellWorld;

/// A cell, its world on the heap and the scene it was built with.
pub struct Cell {
    job: Job,
    world: Box<dyn Driven>,
    shim: Shim,
}

impl std::fmt::Debug for Cell {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Cell")
            .field("scene", &self.job.scene.source)
            .field("particles", &self.world.len())
            .field("steps", &self.world.steps())
            .finish_non_exhaustive()
    }
}

impl Cell {
    /// The cell of `scene`'s packing (generated or read), prepared as a run's first step is
    /// (overlaps, the starting step checked against the bound); no stage is run.
    pub fn new(scene: Scene) -> Result<Self, InputError> {
        Self::of_job(prepare(scene)?)
    }

    /// The cell of a prepared job or of a checkpoint's ([`crate::run::resume`]).
    pub fn of_job(mut job: Job) -> Result<Self, InputError> {
        let mut world = build_cell_world(&job)?;
        let events = job.resume.as_ref().map(|r| r.header.events.clone()).unwrap_or_default();
        job.particles = Vec::new();
        if job.resume.is_none() {
            let damping = Damping::Ratio(job.scene.numerics.damping_ratio);
            world
                .set_damping(damping, job.resolved.params.damp_rotations)
                .map_err(|e| InputError::at(&job.resolved.source, None, None, e))?;
        }
        Ok(Self { job, world, shim: Shim { counts: events, messages: Vec::new() } })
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
        let words = self.world.save();
        checkpoint::to_bytes(&self.header(), &words)
    }

    fn header(&self) -> Header {
        let (scene, res) = (&self.job.scene, &self.job.resolved);
        Header {
            scene_text: scene.text.clone(),
            scene_source: scene.source.clone(),
            scene_dir: scene.dir.display().to_string(),
            scene_derived: scene.derived,
            source_r_min: res.door.source_r_min,
            r_min: res.r_min,
            count: self.world.len(),
            cell: self.job.cell,
            stage: 0,
            stage_start: 0,
            peak: None,
            wall_s: 0.0,
            history_len: 0,
            history_digest: 0,
            stages_done: Vec::new(),
            events: self.shim.counts.clone(),
            vtk: None,
            drive: crate::drive::Drive::default(),
        }
    }

    /// Deforms the cell as `loading` asks; returns the steps taken. A bad loading is refused
    /// before any step; a refused step stops the call at the last good state
    /// ([`Error::Cell`]).
    pub fn deform(&mut self, loading: &Loading) -> Result<u64, Error> {
        let control = loading.control(self.world.dt())?;
        let until = loading.checked_until()?;
        if self.world.control() != control {
            self.world.set_control(control).map_err(|e| InputError::at("cell", None, None, e))?;
        }
        let (start, t0) = (self.world.steps(), self.world.time());
        loop {
            let done = match until {
                Until::Steps(n) => self.world.steps() - start >= n,
                Until::Duration(d) => self.world.time() - t0 >= d,
            };
            if done {
                return Ok(self.world.steps() - start);
            }
            if let Err(error) = self.world.step(&mut self.shim) {
                return Err(Error::Cell { step: self.world.steps(), error });
            }
            self.shim.margin(self.world.dt_over_dt_crit());
            self.shim.step_taken(self.world.dt_prev());
        }
    }

    /// The damping ratio ξ of the steps to come (global mass damping α̃ = 2·ω̃_max·ξ, the
    /// paper's; the scene's `damping_ratio` when the cell was built).
    pub fn set_damping_ratio(&mut self, xi: f64) -> Result<(), InputError> {
        let rotations = self.job.resolved.params.damp_rotations;
        self.world
            .set_damping(Damping::Ratio(xi), rotations)
            .map_err(|e| InputError::at("cell", None, Some("`damping_ratio`".into()), e))
    }

    /// Strains (ε_a, ε_v, γ and the deformation gradient of the measures) counted from here.
    pub fn reset_strain(&mut self) {
        self.world.reset_strain_reference();
    }

    /// The world, read.
    pub fn view(&self) -> &dyn View {
        self.world.view()
    }

    /// Every measure of the present state.
    pub fn measure(&self) -> Measures {
        self.world.measure()
    }

    /// The homogenised contact stiffness (6×6, Voigt order xx, yy, zz, yz, xz, xy, engineering
    /// shear strains; units of E) of the present contacts: [`dimdem_core::stiffness`].
    pub fn tangent(&self) -> [[f64; 6]; 6] {
        self.world.contact_stiffness()
    }

    /// Δt̃ of the next step.
    pub fn dt(&self) -> f64 {
        self.world.dt()
    }

    /// The kernel's events counted so far.
    pub fn counts(&self) -> &Counts {
        &self.shim.counts
    }

    /// The warnings of the steps so far (stability margin, the paper's bound no longer safe),
    /// taken out.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.shim.messages)
    }

    /// The scene the cell was built with.
    pub fn scene(&self) -> &Scene {
        &self.job.scene
    }
}
