//! The run loop: the world built (or loaded from a checkpoint) and checked, then the stages in
//! order, each driven by [`Drive`] step by step, with the rows, checkpoints and stage ends handed
//! to the sinks as they come; the outcome is put together at the end, well or not.

use std::sync::atomic::Ordering;
use std::time::Instant;

use dimdem_core::{stability, AddError, Backend, Cell, Damping, Measures, Number, Real, World};

use crate::checkpoint::Header;
use crate::drive::{Action, Budget, Drive};
use crate::error::{Error, InputError};
use crate::output::{History, Row, StageReport};
use crate::resolve::Stage;
use crate::scene::StageKind;
use crate::shim::Shim;
use crate::view::View;

use super::kernel::Attached;
use super::outcome::{self, End};
use super::sink::Sinks;
use super::{Failure, Job, Outcome, Reporter, StageInfo, STOP};

/// A run in progress: its world, the bookkeeping a checkpoint keeps, and what it is attached to.
struct Runner<'j, 'a, 'b, W> {
    job: &'j Job,
    w: &'j mut W,
    sinks: Sinks<'a, 'b>,
    reporter: &'a mut dyn Reporter,
    shim: Shim,
    drive: Drive,
    history: History,
    peak: Option<[f64; 2]>,
    shear_peak: Option<[f64; 2]>,
    stage_start: u64,
    reports: Vec<StageReport>,
    wall0: f64,
    started: Instant,
}

/// Runs `job` on a world of the given type to its end.
pub(super) fn simulate<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(
    job: &Job,
    (sinks, reporter): Attached<'_, '_>,
) -> Result<Outcome, Failure> {
    // built in place on the heap: no world-sized value on the stack, whatever the capacity
    let mut slot = Box::<World<R, N, P, B, PR>>::new_uninit();
    let w = build_world::<R, N, P, B, PR>(job, &mut slot)?;
    let mut run = Runner::new(job, w, Sinks(sinks), reporter)?;
    let inputs = outcome::inputs(job, run.w.len(), [run.w.r_min(), run.w.r_max()]);
    run.sinks.each(|s| s.start(job))?;
    let status = run.stages();
    let end = End {
        inputs,
        status: &status,
        wall_s: run.wall_s(),
        peak: run.peak,
        shear_peak: run.shear_peak,
        kernel: format!("{}/{}", R::NAME, B::NAME),
        capacity: [N, P],
        dt_paper: run.w.dt_crit_paper(),
        stages: std::mem::take(&mut run.reports),
        events: run.shim.counts.clone(),
    };
    let out = outcome::outcome(job, &*run.w, std::mem::take(&mut run.history), end);
    let ended = run.end_state();
    let finished = ended.and_then(|()| run.sinks.each(|s| s.finish(&out, &mut *run.reporter)));
    if let Err(error) = finished {
        return Err(Failure { error, outcome: Some(Box::new(out)) });
    }
    match status {
        Ok(()) => Ok(out),
        Err(error) => Err(Failure { error, outcome: Some(Box::new(out)) }),
    }
}

/// The world of `job` in `slot` ([`setup`]): a run's, or a step-by-step cell's.
pub(crate) fn build_world<'s, R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(
    job: &Job,
    slot: &'s mut Box<core::mem::MaybeUninit<World<R, N, P, B, PR>>>,
) -> Result<&'s mut World<R, N, P, B, PR>, InputError> {
    let src = &job.resolved.source;
    let w = World::new_in_place_with_cell(slot, job.resolved.params, cell_of(job)?)
        .map_err(|e| InputError::at(src, None, None, e))?;
    setup(w, job)?;
    Ok(w)
}

/// The cell a job starts in.
fn cell_of(job: &Job) -> Result<Cell, InputError> {
    match job.matrix {
        Some(m) => Cell::from_matrix(m),
        None => Cell::new(job.cell),
    }
    .map_err(|e| InputError::at(&job.resolved.source, None, None, e))
}

/// The empty world `w` given `job`'s particles, or its checkpoint's state; a fresh one is
/// prepared and refused before any step when its step is above the policy's bound.
fn setup<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>(
    w: &mut World<R, N, P, B, PR>,
    job: &Job,
) -> Result<(), InputError> {
    let res = &job.resolved;
    let src = &res.source;
    let bad = |e: &dyn std::fmt::Display| InputError::at(src, None, None, e);
    for (i, q) in job.particles.iter().enumerate() {
        match w.add_particle(*q) {
            Ok(_) => {}
            Err(AddError::Full(e)) => return Err(bad(&format!("particle {}: capacity {} reached", i + 1, e.capacity))),
            Err(e) => return Err(bad(&format!("particle {}: {e}", i + 1))),
        }
    }
    if let Some(r) = &job.resume {
        w.load(&r.words).map_err(|e| InputError::new(format!("checkpoint does not fit this scene's kernel: {e}")))?;
    } else {
        w.prepare().map_err(|e| bad(&e))?;
        // refused before any step: the policy's bound at the starting contacts
        if let Err(e) = stability::check(res.params.policy, w.dt(), w.dt_crit_paper(), w.omega_bound()) {
            return Err(bad(&format!("refused before any step: {e}")));
        }
    }
    // the kernel resolved the step from the same particles as the scene was: the same number
    let adaptive = res.params.time_step.is_adaptive();
    if (!adaptive && w.dt().to_bits() != res.dt.to_bits()) || w.r_min().to_bits() != res.r_min.to_bits() {
        return Err(bad(&format!(
            "the kernel's step {} (R_min {}) is not the scene's {} (R_min {})",
            Number(w.dt()),
            Number(w.r_min()),
            Number(res.dt),
            Number(res.r_min)
        )));
    }
    Ok(())
}

impl<'j, 'a, 'b, R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize>
    Runner<'j, 'a, 'b, World<R, N, P, B, PR>>
{
    /// The run of `job` on `w`, continuing the bookkeeping of its checkpoint when it resumes.
    fn new(
        job: &'j Job,
        w: &'j mut World<R, N, P, B, PR>,
        sinks: Sinks<'a, 'b>,
        reporter: &'a mut dyn Reporter,
    ) -> Result<Self, InputError> {
        let mut run = Self {
            job,
            w,
            sinks,
            reporter,
            shim: Shim::default(),
            drive: Drive::default(),
            history: History::new(),
            peak: None,
            shear_peak: None,
            stage_start: 0,
            reports: Vec::new(),
            wall0: 0.0,
            started: Instant::now(),
        };
        if let Some(r) = &job.resume {
            let h = &r.header;
            run.history = History::parse(&r.history).map_err(|line| {
                InputError::at(&r.dir.join("history.csv").display().to_string(), Some(line), None, "not a history row")
            })?;
            (run.stage_start, run.peak, run.shear_peak) = (h.stage_start, h.peak, h.shear_peak);
            (run.wall0, run.drive) = (h.wall_s, h.drive);
            run.reports.clone_from(&h.stages_done);
            run.shim.counts = h.events.clone();
        }
        for msg in &job.resolved.warnings {
            run.reporter.warning(&format!("warning: {}: {msg}", job.resolved.source));
        }
        run.started = Instant::now();
        Ok(run)
    }

    fn wall_s(&self) -> f64 {
        self.wall0 + self.started.elapsed().as_secs_f64()
    }

    /// Every stage from the first (or the one a resume continues) to the last, or to the first
    /// that fails.
    fn stages(&mut self) -> Result<(), Error> {
        let first = self.job.resume.as_ref().map_or(0, |r| r.header.stage);
        for (si, st) in self.job.resolved.stages.iter().enumerate().skip(first) {
            if self.job.resume.is_none() || si != first {
                self.start_stage(si, st)?;
            }
            self.reporter.stage_started(&StageInfo {
                number: si + 1,
                kind: st.kind.name(),
                expected_steps: Drive::expected_steps(st, self.job.resolved.dt),
                start_step: self.stage_start,
                step: self.w.steps(),
                plane: crate::drive::shears_a_plane(st).then(|| crate::drive::plane(st)),
            });
            let outcome = self.steps(si, st);
            self.reporter.stage_ended();
            let m = self.end_stage(si, st, outcome.is_ok())?;
            let steps = self.w.steps() - self.stage_start;
            let status = outcome.as_ref().map_or_else(Error::status, |()| "ok");
            let plane = crate::drive::shears_a_plane(st).then(|| crate::drive::plane(st));
            if let Some(w) = self.drive.held.warning(st, si + 1) {
                self.reporter.warning(&format!("warning: {w}"));
            }
            let mut report = outcome::report(st.kind.name(), steps, status, &m, plane);
            report.held_stress_drift = self.drive.held.report(st);
            self.reports.push(report);
            outcome?;
        }
        Ok(())
    }

    /// Stage `si` starts: its control and damping (mass, local, dashpots) set, strains measured
    /// from here, its first row.
    fn start_stage(&mut self, si: usize, st: &Stage) -> Result<(), Error> {
        self.drive = Drive::starting_at(self.w.time());
        let damping = Damping::Ratio(st.damping_ratio);
        let damp_rotations = self.job.resolved.params.damp_rotations;
        let set = self.w.set_control(st.control()).and_then(|()| self.w.set_damping(damping, damp_rotations));
        let set = set.and_then(|()| self.w.set_local_damping(st.local_damping));
        if let Err(e) = set.and_then(|()| self.w.set_restitution(st.restitution)) {
            let msg = format!("stage {} ({}): {e}", si + 1, st.kind.name());
            return Err(InputError::at(&self.job.resolved.source, None, None, msg).into());
        }
        self.w.reset_strain_reference();
        self.stage_start = self.w.steps();
        self.row(si, st, self.w.measure())?;
        let w: &dyn View = &*self.w;
        self.sinks.each(|s| s.stage_started(si, w))
    }

    /// A history row of stage `si` at the present state, measured as `m`, in memory and to the
    /// sinks.
    fn row(&mut self, si: usize, st: &Stage, m: Measures) -> Result<(), Error> {
        let row = Row::of(si, st, &self.drive, m);
        self.history.push(&row);
        self.reporter.row(&row.m);
        self.sinks.each(|s| s.row(&row))
    }

    /// The peak of the shear stages so far takes the state after the step just taken into
    /// account, at every step (so it does not depend on how often rows are taken), from the
    /// stress of the force pass ([`World::stress_now`], the history's to round-off): q/p at the
    /// cell's ε_a in axial shear stages (only the diagonal enters q = σ_zz − (σ_xx + σ_yy)/2),
    /// τ/σ_n at γ in simple shear stages.
    fn track_peak(&mut self, st: &Stage) {
        let (diag, shear) = self.w.stress_now();
        if st.kind.is_shear() {
            let s = [[diag[0], 0.0, 0.0], [0.0, diag[1], 0.0], [0.0, 0.0, diag[2]]];
            let (_, _, q_over_p) = dimdem_core::invariants(&s);
            self.peak = Some(larger_peak(self.peak, q_over_p, self.w.cell().strain()[2]));
        } else if st.kind == StageKind::SimpleShear {
            let (gamma, tau) = crate::drive::controlled(st, (diag, shear), self.w.cell());
            let ratio = crate::output::ratio_to_normal(tau, diag[crate::drive::plane(st).1]);
            self.shear_peak = Some(larger_peak(self.shear_peak, ratio, gamma));
        }
    }

    /// Stage `si` stepped to its end condition, its budget or its first error.
    fn steps(&mut self, si: usize, st: &Stage) -> Result<(), Error> {
        let res = &self.job.resolved;
        let (stage, kind) = (si + 1, st.kind.name());
        loop {
            let k = self.w.steps() - self.stage_start;
            let action = self.drive.next(st, k, &*self.w);
            if action == Action::Done {
                return Ok(());
            }
            // a reversal, or a stage ramping its rate up (every step: the factor follows time)
            if action == Action::Reverse || st.ramp_strain > 0.0 {
                let s = self.drive.ramp(st, self.w.time(), self.w.dt());
                self.w
                    .adjust_control(st.control_in(self.drive.direction * s))
                    .map_err(|e| InputError::at(&res.source, None, None, format!("stage {stage} ({kind}): {e}")))?;
            }
            match self.drive.budget(st, k, &*self.w) {
                Budget::Done => return Ok(()),
                Budget::Exhausted(what) => return Err(Error::Budget { stage, kind, step: self.w.steps(), what }),
                Budget::Left => {}
            }
            self.step(si, st)?;
        }
    }

    /// One step of stage `si`, and what follows it: the warnings, the row, the sinks, a
    /// checkpoint when one is due or Ctrl-C was pressed.
    fn step(&mut self, si: usize, st: &Stage) -> Result<(), Error> {
        let (stage, kind) = (si + 1, st.kind.name());
        if let Err(error) = self.w.step_with(&mut self.shim) {
            return Err(Error::Step { stage, kind, step: self.w.steps(), error });
        }
        self.shim.margin(self.w.dt_over_dt_crit());
        self.shim.step_taken(self.w.dt_prev());
        self.reporter.stepped(&*self.w);
        for msg in self.shim.messages.drain(..) {
            self.reporter.warning(&msg);
        }
        self.track_peak(st);
        let (diag, shear) = self.w.stress_now();
        self.drive.held.track(st, diag, shear, self.w.steps());
        let step = self.w.steps();
        if step % self.job.resolved.output_every == 0 {
            self.row(si, st, self.w.measure())?;
        }
        let w: &dyn View = &*self.w;
        self.sinks.each(|s| s.stepped(w))?;
        let stop = STOP.load(Ordering::Relaxed) || self.reporter.stop_requested();
        if stop || self.sinks.want_checkpoint(step) {
            let path = self.checkpoint(si)?;
            if stop {
                let resume = path.as_ref().map(|p| {
                    let out = p.parent().unwrap_or_else(|| std::path::Path::new("."));
                    format!("dimdem run --resume {} --out {}", p.display(), out.display())
                });
                return Err(Error::Interrupted { checkpoint: path, resume });
            }
        }
        Ok(())
    }

    /// A checkpoint of the present state, in stage `si`, to the sinks; the path one wrote it to.
    fn checkpoint(&mut self, si: usize) -> Result<Option<std::path::PathBuf>, Error> {
        let header = self.header(si);
        let Some(words) = self.words() else {
            let e = std::io::Error::other("the state did not fit its own size");
            return Err(Error::io(format!("checkpoint-{:09}.bin", self.w.steps()), e));
        };
        self.sinks.checkpoint(self.w.steps(), &header, &words)
    }

    /// The present state as checkpoint bytes, in the last stage, to the sinks that want it.
    fn end_state(&mut self) -> Result<(), Error> {
        if !self.sinks.want_end_state() {
            return Ok(());
        }
        let header = self.header(self.job.resolved.stages.len().saturating_sub(1));
        let bytes = self.words().map_or_else(Vec::new, |w| crate::checkpoint::to_bytes(&header, &w));
        self.sinks.each(|s| s.end_state(&bytes))
    }

    /// The kernel's whole state.
    fn words(&mut self) -> Option<Vec<u64>> {
        let mut words = vec![0u64; self.w.state_words()];
        self.w.save(&mut words).map(|_| words)
    }

    /// The host's side of a checkpoint in stage `si`.
    fn header(&self, si: usize) -> Header {
        Header {
            stage: si,
            stage_start: self.stage_start,
            peak: self.peak,
            shear_peak: self.shear_peak,
            wall_s: self.wall_s(),
            stages_done: self.reports.clone(),
            drive: self.drive,
            ..Header::of_job(self.job, self.w.len(), self.shim.counts.clone())
        }
    }

    /// Stage `si` ended (`ok` when at its end condition): a last row at its end state, then
    /// the sinks'; the measures of that state, for the stage's report.
    fn end_stage(&mut self, si: usize, st: &Stage, ok: bool) -> Result<Measures, Error> {
        let m = self.w.measure();
        if self.history.last_step() != Some(m.step) && self.w.steps() != self.stage_start {
            // a stage that failed keeps its rows: its last one is taken however the sinks fare
            let _ = self.row(si, st, m);
        }
        let w: &dyn View = &*self.w;
        self.sinks.each(|s| s.stage_ended(si, ok, w))?;
        Ok(m)
    }
}

/// The peak of the shear stages so far: the q/p of largest magnitude, with its sign (an
/// extension stage peaks at a negative q/p), and the ε_a where it was.
fn larger_peak(peak: Option<[f64; 2]>, q_over_p: f64, eps_a: f64) -> [f64; 2] {
    match peak {
        Some(p) if p[0].abs() >= q_over_p.abs() => p,
        _ => [q_over_p, eps_a],
    }
}
