//! One step ([`World::step_with`] runs [`World::step_body`] through the instruction-set
//! dispatch): the stability check, the loading of the cell, the dry run, the rebuild
//! decision, the commit, the force pass, the boundary work and the events.

use crate::control::ServoInput;
use crate::integrate::damping_work;
use crate::neighbors::must_rebuild;
use crate::particles::REFERENCE_ERROR;
use crate::{
    stability, AxisControl, Backend, ConfigError, Event, Leapfrog, NoObserver, Observer, Real, StepError, TimeStep,
    MAX_SIZE_RATIO, MAX_STRAIN_PER_STEP,
};

use super::kinematics::{Current, Kin, Predicted};
use super::World;

impl<R: Real, const N: usize, const P: usize, B: Backend<R>> World<R, N, P, B> {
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
        if let Err(e) = stability::check(self.policy(), dt, self.dt_crit_paper(), self.stats.omega_b) {
            if let StepError::Unstable { bound, .. } = e {
                obs.event(Event::Refused { step: self.step, bound: Some(bound) });
            }
            return Err(e);
        }
        // loading
        let mut servo = self.servo;
        let mut rates = [0.0; 3];
        let phi = self.vol_particles / self.cell.volume();
        for k in 0..3 {
            rates[k] = match self.control.axes[k] {
                AxisControl::Rate(r) => r,
                AxisControl::Stress { target, max_rate } => servo[k].rate(
                    &self.params.servo,
                    &ServoInput {
                        target,
                        stress: self.stats.diag[k],
                        modulus: self.stats.modulus[k],
                        side: self.cell.h[k],
                        solid_fraction: phi,
                        dt,
                        max_rate,
                    },
                ),
            };
            if (rates[k] * dt).abs() > MAX_STRAIN_PER_STEP || rates[k].is_nan() {
                return Err(ConfigError::OutOfRange {
                    name: "strain_rate",
                    value: rates[k],
                    min: -MAX_STRAIN_PER_STEP / dt,
                    max: MAX_STRAIN_PER_STEP / dt,
                }
                .into());
            }
        }
        let h_new = self.cell.advanced(rates, dt);
        if let Err((axis, side, min)) = self.check_cell(h_new) {
            return Err(StepError::CellTooSmall { axis, side, min });
        }
        let hr = Self::real_h(h_new);
        let inv_h = [
            R::from_f64(2.0 / (self.cell.h[0] + h_new[0])),
            R::from_f64(2.0 / (self.cell.h[1] + h_new[1])),
            R::from_f64(2.0 / (self.cell.h[2] + h_new[2])),
            R::ZERO,
        ];
        let kin = Kin { lf: Leapfrog::variable(kick, dt, self.alpha), inv_h, frictional: self.frictional };
        // dry run
        let n = self.p.n;
        let (max_disp2, max_du) = self.dry_run(&kin, hr)?;
        let max_disp = crate::math::sqrt64(max_disp2.to_f64());
        let mut shrink = 0.0f64;
        for (hn, href) in h_new.iter().zip(self.h_ref.iter()) {
            shrink = shrink.max(1.0 - hn / href);
        }
        let skin = self.params.skin;
        // the packed reference positions are off by < 2⁻²⁰ of a side: add it
        let rounding = h_new.iter().fold(0.0f64, |a, &x| a.max(x)) * REFERENCE_ERROR;
        let rebuild = must_rebuild(max_disp + rounding, shrink, self.cutoff_max(), skin);
        let skin_r = R::from_f64(skin);
        if rebuild {
            let view = Predicted(&self.p, &kin);
            self.nb.build_grid(&view, n, h_new, self.cutoff_max());
            self.nb.count(&view, n, hr, skin_r, self.frictional)?;
        }
        // commit
        let alpha_dt = R::from_f64(self.alpha * kick);
        let damp = self.commit_kinematics(&kin, alpha_dt > R::ZERO);
        self.damping_loss += damping_work(alpha_dt.to_f64(), damp);
        let v_old = self.cell.volume();
        let sigma_old = self.stats.diag;
        self.cell.h = h_new;
        self.servo = servo;
        self.rates = rates;
        self.step += 1;
        self.time += dt;
        if rebuild {
            let view = Current(&self.p);
            self.nb.commit(&view, n, hr, skin_r, self.frictional);
            self.p.mark_reference();
            self.h_ref = h_new;
            obs.event(Event::NeighbourRebuild { step: self.step, pairs: self.nb.len });
        }
        // the next step: the same, or the longest an adaptive schedule may take, which the force
        // pass bounds the stiffness growth for (the displacements scale with the step)
        let next = if adaptive.is_some() { self.adaptive_candidate(dt) } else { dt };
        let approach = R::from_f64(2.0 * max_du.to_f64() * (next / dt) + self.strain_approach(rates, next));
        self.force_pass(R::from_f64(dt), R::from_f64(next), approach);
        self.dt_prev = dt;
        self.dt = match adaptive {
            Some(safety) => self.adapted(safety, next),
            None => dt,
        };
        // boundary work, trapezoidal: V·Σ_k σ_kk·Δε_k with Δε_k = rate_k·Δt̃
        let v_mid = 0.5 * (v_old + self.cell.volume());
        for k in 0..3 {
            self.boundary_work += v_mid * 0.5 * (sigma_old[k] + self.stats.diag[k]) * rates[k] * dt;
        }
        self.emit(obs);
        Ok(())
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
        if let Err((axis, side, min)) = self.check_cell(self.cell.h) {
            return Err(ConfigError::CellTooSmall { axis, side, min }.into());
        }
        self.alpha = self.damping_alpha();
        let n = self.p.n;
        let h = Self::real_h(self.cell.h);
        let skin = R::from_f64(self.params.skin);
        let view = Current(&self.p);
        self.nb.build_grid(&view, n, self.cell.h, self.cutoff_max());
        self.nb.count(&view, n, h, skin, self.frictional)?;
        let view = Current(&self.p);
        self.nb.commit(&view, n, h, skin, self.frictional);
        self.p.mark_reference();
        self.h_ref = self.cell.h;
        // an adaptive schedule starts from safety·Δt̃_c and takes the bound of the starting
        // contacts (and the first step is kicked over it: the velocities given are at −½)
        let next = match self.params.time_step {
            TimeStep::Adaptive { .. } => self.adaptive_candidate(self.params.time_step.resolve(self.r_min)),
            _ => self.dt,
        };
        let approach = self.approach_now(next);
        self.force_pass(R::ZERO, R::from_f64(next), approach);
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
        R::from_f64(2.0 * m.to_f64() + self.strain_approach(self.rates, dt_next))
    }

    fn strain_approach(&self, rates: [f64; 3], dt: f64) -> f64 {
        let r = rates.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        r * dt * self.cutoff_max()
    }

    #[inline(always)]
    fn emit<O: Observer>(&mut self, obs: &mut O) {
        let dt = self.dt;
        let ratio = dt * self.stats.omega_b / 2.0;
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
        for k in 0..3 {
            if let AxisControl::Stress { target, .. } = self.control.axes[k] {
                let s = self.stats.diag[k];
                if !self.converged[k] && (s - target).abs() <= 0.01 * target.abs() {
                    self.converged[k] = true;
                    obs.event(Event::ServoConverged { step: self.step, axis: k, stress: s });
                }
            }
        }
    }
}
