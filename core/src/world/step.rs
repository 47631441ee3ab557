//! One step ([`World::step_with`] runs [`World::step_body`] through the instruction-set
//! dispatch): the stability check, the loading of the cell, the dry run, the rebuild
//! decision, the commit, the force pass, the boundary work and the events.

use crate::control::{ServoAxis, ServoInput, SHEAR_AXES};
use crate::integrate::damping_work;
use crate::mat3;
use crate::metric::{Affine, Metric};
use crate::neighbors::must_rebuild;
use crate::particles::REFERENCE_ERROR;
use crate::{
    stability, AxisControl, Backend, ConfigError, Event, Flow, Leapfrog, LocalDamping, NoObserver, Observer, Real,
    StepError, TimeStep, MAX_SIZE_RATIO, MAX_SPEED, MAX_STRAIN_PER_STEP,
};

use super::kinematics::{Current, Kin, Predicted};
use super::World;

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> World<R, N, P, B, PR> {
    /// One step with no observer.
    pub fn step(&mut self) -> Result<(), StepError> {
        self.step_with(&mut NoObserver)
    }

    /// `count` steps; stops at the first error.
    pub fn run(&mut self, count: u64) -> Result<(), StepError> {
        for _ in 0..count {
            self.step()?;
        }
        Ok(())
    }

    #[inline(always)]
    pub(super) fn step_body<O: Observer>(&mut self, obs: &mut O) -> Result<(), StepError> {
        self.prepare()?;
        if self.is_general() {
            self.step_in::<O, true>(obs)
        } else {
            self.step_in::<O, false>(obs)
        }
    }

    /// The rates of the step: given, or the servo's for a stress-controlled component
    /// (updating the copy `servo` of its memory). Each rate is refused beyond
    /// min([`MAX_STRAIN_PER_STEP`]/Δt̃, [`MAX_SPEED`]/L̃): the cell strained by at most 1 % a
    /// step, and the flow's velocity across the cell's longest edge L̃ ([`crate::Cell::extent`])
    /// no faster than a particle may be given. (Without the second, a rate of 10²⁴⁵ at a
    /// denormal Δt̃ strains the cell by nothing, but the dashpots' forces from its velocities
    /// overflow.)
    fn loading(&self, servo: &mut [ServoAxis; 6], dt: f64) -> Result<Flow, StepError> {
        let mut flow = Flow { spin: self.control.spin, ..Flow::default() };
        let phi = self.vol_particles / self.cell.volume();
        let widths = self.cell.widths();
        let mut rate = |k: usize, a: AxisControl, stress: f64, modulus: f64, side: f64| match a {
            AxisControl::Rate(r) => r,
            AxisControl::Stress { target, max_rate } => servo[k].rate(
                &self.params.servo,
                &ServoInput { target, stress, modulus, side, solid_fraction: phi, dt, max_rate },
            ),
        };
        let axes = self.axis_controls();
        for k in 0..3 {
            flow.rates[k] = rate(k, axes[k], self.stats.diag[k], self.stats.modulus[k], widths[k]);
        }
        if let Some(path) = self.control.path {
            let ff = path.feedforward(flow.rates[2]);
            flow.rates[0] += ff[0];
            flow.rates[1] += ff[1];
        }
        for (k, &(a, b)) in SHEAR_AXES.iter().enumerate() {
            let side = widths[a].min(widths[b]);
            flow.shear[k] = rate(3 + k, self.control.shear[k], self.stats.shear[k], self.stats.shear_modulus[k], side);
        }
        let extent = self.cell.extent();
        let limit = (MAX_STRAIN_PER_STEP / dt).min(MAX_SPEED / extent);
        for (name, values) in [("strain_rate", flow.rates), ("shear_rate", flow.shear), ("spin", flow.spin)] {
            for r in values {
                if (r * dt).abs() > MAX_STRAIN_PER_STEP || r.abs() * extent > MAX_SPEED || r.is_nan() {
                    return Err(ConfigError::OutOfRange { name, value: r, min: -limit, max: limit }.into());
                }
            }
        }
        Ok(flow)
    }

    /// The controls of the axes this step: the stage's, with a stress path's targets for x and
    /// y from the last measured σ̃_zz.
    fn axis_controls(&self) -> [AxisControl; 3] {
        let mut axes = self.control.axes;
        if let Some(path) = self.control.path {
            let targets = path.lateral_targets(self.stats.diag[2]);
            for k in 0..2 {
                if let AxisControl::Stress { max_rate, .. } = axes[k] {
                    axes[k] = AxisControl::Stress { target: targets[k], max_rate };
                }
            }
        }
        axes
    }

    /// One step on a box under axial loading (`G = false`) or on a general cell.
    #[inline(always)]
    fn step_in<O: Observer, const G: bool>(&mut self, obs: &mut O) -> Result<(), StepError> {
        let adaptive = match self.params.time_step {
            TimeStep::Adaptive { safety } => Some(safety),
            _ => None,
        };
        // an adaptive step never strains the cell by more than the kernel takes, even right
        // after the loading changed
        let dt = if adaptive.is_some() { self.dt.min(self.strain_cap()) } else { self.dt };
        // the velocities live at half steps: they are kicked over the mean of the step before
        // and this one (both the same with a fixed step)
        let kick = 0.5 * (self.dt_prev + dt);
        if let Err(e) = stability::check(self.policy(), dt, self.dt_crit_paper(), self.omega_bound()) {
            if let StepError::Unstable { bound, .. } = e {
                obs.event(Event::Refused { step: self.step, bound: Some(bound) });
            }
            return Err(e);
        }
        let mut servo = self.servo;
        let flow = self.loading(&mut servo, dt)?;
        let stepped = self.cell.advanced(&flow.gradient(), dt);
        // a general cell leaning too far is re-mapped to its less skewed twin
        let (cell_new, flip) = match if G { stepped.reduced(self.params.flip_tilt) } else { None } {
            Some((c, t)) => (c, Some(t)),
            None => (stepped, None),
        };
        if let Err((axis, side, min)) = self.check_cell(&cell_new.h) {
            return Err(StepError::CellTooSmall { axis, side, min });
        }
        let h_new = cell_new.h;
        let hr = Metric::<R, G>::new(&h_new);
        let (old, new) = (self.cell.sides(), stepped.sides());
        let inv_h = [
            R::from_f64(2.0 / (old[0] + new[0])),
            R::from_f64(2.0 / (old[1] + new[1])),
            R::from_f64(2.0 / (old[2] + new[2])),
            R::ZERO,
        ];
        let inv_m = if G {
            let mut mid = self.cell.h;
            for r in 0..3 {
                for c in 0..3 {
                    mid[r][c] = 0.5 * (mid[r][c] + stepped.h[r][c]);
                }
            }
            mat3::inverse(&mid).unwrap_or([[0.0; 3]; 3]).map(|r| r.map(R::from_f64))
        } else {
            [[R::ZERO; 3]; 3]
        };
        let flip = flip.map(|t| t.map(|r| r.map(|x| R::from_f64(f64::from(x)))));
        let turn = (G && flow.spin != [0.0; 3]).then(|| {
            let t = Affine::<R, G>::new(&flow, dt).turn;
            let back = [0, 1, 2].map(|r| [0, 1, 2].map(|c| t[c][r]));
            (t, back)
        });
        let lf = Leapfrog::variable(kick, dt, self.alpha);
        let lf_spin = Leapfrog::variable(kick, dt, self.alpha_spin());
        let damp_spin = if self.params.damp_rotations { 1.0 } else { 0.0 };
        let local = LocalDamping::new(self.params.local_damping, self.dt_prev);
        let kin = Kin { lf, lf_spin, damp_spin, local, inv_h, inv_m, flip, turn, frictional: self.frictional };
        // dry run
        let n = self.p.n;
        let (max_disp2, max_du) = self.dry_run(&kin, &hr)?;
        let max_disp = crate::math::sqrt64(max_disp2.to_f64());
        let (shrink, scale) = self.shrink_since_rebuild::<G>(&h_new);
        let skin = self.params.skin;
        // the packed reference positions are off by < 2⁻²⁰ of a side: add it
        let rounding = scale * REFERENCE_ERROR;
        let rebuild = must_rebuild(max_disp + rounding, shrink, self.cutoff_max(), skin) || flip.is_some();
        let skin_r = R::from_f64(skin);
        if rebuild {
            let view = Predicted::<R, N, G>(&self.p, &kin);
            self.nb.build_grid(&view, n, cell_new.widths(), skin);
            self.nb.count(&view, n, &hr, skin_r, self.frictional)?;
        }
        // commit
        let damped = R::from_f64(self.alpha * kick) > R::ZERO || self.params.local_damping > 0.0;
        let power = self.commit_kinematics::<G>(&kin, damped, self.alpha);
        self.damping_loss += damping_work(kick, power);
        let v_old = self.cell.volume();
        let (sigma_old, tau_old) = (self.stats.diag, self.stats.shear);
        self.cell = cell_new;
        self.servo = servo;
        self.flow = flow;
        self.step += 1;
        self.time += dt;
        if let Some(flips) = flip.map(|_| self.cell.flips) {
            obs.event(Event::Flip { step: self.step, flips });
        }
        if rebuild {
            let view = Current(&self.p);
            self.nb.commit(&view, n, &hr, skin_r, self.frictional);
            self.p.mark_reference();
            self.h_ref = h_new;
            obs.event(Event::NeighbourRebuild { step: self.step, pairs: self.nb.len });
        }
        // the next step: the same, or the longest an adaptive schedule may take, which the force
        // pass bounds the stiffness growth for (the displacements scale with the step)
        let next = if adaptive.is_some() { self.adaptive_candidate(dt) } else { dt };
        let approach = R::from_f64(2.0 * max_du.to_f64() * (next / dt) + self.strain_approach(&flow, next));
        self.force_pass::<G>(R::from_f64(dt), R::from_f64(next), approach);
        self.dt_prev = dt;
        self.dt = match adaptive {
            Some(safety) => self.adapted(safety, next),
            None => dt,
        };
        // boundary work, trapezoidal: V·Σ_ij σ_ij·Δε_ij with Δε_ij = rate_ij·Δt̃ (the shear
        // components twice, for ij and ji)
        let v_mid = 0.5 * (v_old + self.cell.volume());
        for k in 0..3 {
            self.boundary_work += v_mid * 0.5 * (sigma_old[k] + self.stats.diag[k]) * flow.rates[k] * dt;
        }
        if G {
            for k in 0..3 {
                self.boundary_work += v_mid * (tau_old[k] + self.stats.shear[k]) * flow.shear[k] * dt;
            }
        }
        self.emit(obs);
        Ok(())
    }

    /// The largest compressive strain of any pair's cut-off since the last rebuild, and the
    /// size of the cell that scales the reference's rounding: per axis for a box; for a
    /// general cell 1 − √(1 − ‖AᵀA − I‖_F) with A = h·h_ref⁻¹ (|A·x|² ≥ (1 − ‖AᵀA − I‖)·|x|²
    /// for any x, so it bounds the shortening of every branch), and ‖h‖_F.
    fn shrink_since_rebuild<const G: bool>(&self, h_new: &crate::Mat3) -> (f64, f64) {
        if !G {
            let mut shrink = 0.0f64;
            for k in 0..3 {
                shrink = shrink.max(1.0 - h_new[k][k] / self.h_ref[k][k]);
            }
            let scale = (0..3).fold(0.0f64, |a, k| a.max(h_new[k][k]));
            return (shrink, scale);
        }
        let Some(inv) = mat3::inverse(&self.h_ref) else { return (1.0, mat3::frobenius(h_new)) };
        let a = mat3::mul(h_new, &inv);
        let dev = mat3::frobenius(&mat3::sub(&mat3::mul(&mat3::transpose(&a), &a), &mat3::IDENTITY));
        let shrink = if dev < 1.0 { 1.0 - crate::math::sqrt64(1.0 - dev) } else { 1.0 };
        (shrink, mat3::frobenius(h_new))
    }

    /// Validates the scene, builds the neighbour list and evaluates the forces, if particles
    /// were added since the last step. Called by [`Self::step`]; call it directly to measure
    /// the initial state.
    pub fn prepare(&mut self) -> Result<(), StepError> {
        if let Some(e) = self.poisoned {
            return Err(e);
        }
        if self.ready {
            return Ok(());
        }
        if self.p.n == 0 {
            return Err(ConfigError::Empty.into());
        }
        let ratio = self.r_max / self.r_min;
        if ratio > MAX_SIZE_RATIO {
            return Err(ConfigError::SizeRatio { ratio, max: MAX_SIZE_RATIO }.into());
        }
        if let Err((axis, side, min)) = self.check_cell(&self.cell.h) {
            return Err(ConfigError::CellTooSmall { axis, side, min }.into());
        }
        self.alpha = self.damping_alpha();
        if self.is_general() {
            self.prepare_in::<true>()
        } else {
            self.prepare_in::<false>()
        }
    }

    fn prepare_in<const G: bool>(&mut self) -> Result<(), StepError> {
        let n = self.p.n;
        let h = Metric::<R, G>::new(&self.cell.h);
        let skin = R::from_f64(self.params.skin);
        let view = Current(&self.p);
        self.nb.build_grid(&view, n, self.cell.widths(), self.params.skin);
        self.nb.count(&view, n, &h, skin, self.frictional)?;
        let view = Current(&self.p);
        self.nb.commit(&view, n, &h, skin, self.frictional);
        self.p.mark_reference();
        self.h_ref = self.cell.h;
        // an adaptive schedule starts from safety·Δt̃_c and takes the bound of the starting
        // contacts (and the first step is kicked over it: the velocities given are at −½)
        let next = match self.params.time_step {
            TimeStep::Adaptive { .. } => self.adaptive_candidate(self.params.time_step.resolve(self.r_min)),
            _ => self.dt,
        };
        let approach = self.approach_now(next);
        self.force_pass::<G>(R::ZERO, R::from_f64(next), approach);
        if let TimeStep::Adaptive { safety } = self.params.time_step {
            self.dt = self.adapted(safety, next);
            self.dt_prev = self.dt;
        }
        self.ready = true;
        Ok(())
    }

    /// How much closer two listed particles can come in one step at the present velocities
    /// (the next step's velocities are not known yet; this step's are the estimate): twice the
    /// largest L1 displacement plus the cell's largest compression across a pair cut-off.
    fn approach_now(&self, dt_next: f64) -> R {
        let p = &self.p;
        let dt = R::from_f64(dt_next);
        let mut m = R::ZERO;
        for i in 0..p.n {
            m = m.max((p.um[i][0].abs() + p.um[i][1].abs() + p.um[i][2].abs()) * dt);
        }
        R::from_f64(2.0 * m.to_f64() + self.strain_approach(&self.flow, dt_next))
    }

    /// How much the flow can shorten a pair's cut-off over a step: the largest axis rate for
    /// an axial flow, ‖D‖_F (which bounds |D·d|/|d|) otherwise, times Δt̃ and the cut-off.
    fn strain_approach(&self, flow: &Flow, dt: f64) -> f64 {
        let r = if flow.is_axial() {
            flow.rates.iter().fold(0.0f64, |a, &x| a.max(x.abs()))
        } else {
            mat3::frobenius(&flow.stretching())
        };
        r * dt * self.cutoff_max()
    }

    #[inline(always)]
    fn emit<O: Observer>(&mut self, obs: &mut O) {
        let dt = self.dt;
        let ratio = dt * self.omega_bound() / 2.0;
        let band = (ratio * 10.0).clamp(0.0, 10.0) as u8;
        if band != self.margin_band && (band >= 5 || self.margin_band >= 5) {
            obs.event(Event::StabilityMargin { step: self.step, dt_over_dt_crit: ratio });
        }
        self.margin_band = band;
        let rig = self.dt_crit_rigorous();
        let unsafe_now = rig < self.dt_crit_paper();
        if unsafe_now && !self.heuristic_unsafe {
            obs.event(Event::HeuristicUnsafe { step: self.step, dt_rigorous: rig, dt_paper: self.dt_crit_paper() });
        }
        self.heuristic_unsafe = unsafe_now;
        let measured = [self.stats.diag, self.stats.shear];
        // within 1 % of the target, or of the mean stress for a shear target (often 0)
        let mean = (measured[0][0] + measured[0][1] + measured[0][2]).abs() / 3.0;
        let axes = self.axis_controls();
        for k in 0..6 {
            let control = if k < 3 { axes[k] } else { self.control.shear[k - 3] };
            if let AxisControl::Stress { target, .. } = control {
                let s = measured[k / 3][k % 3];
                let scale = if k < 3 { target.abs() } else { target.abs().max(mean) };
                if !self.converged[k] && (s - target).abs() <= 0.01 * scale {
                    self.converged[k] = true;
                    obs.event(Event::ServoConverged { step: self.step, axis: k, stress: s });
                }
            }
        }
    }
}
