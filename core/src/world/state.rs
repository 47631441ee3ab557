//! The state as 64-bit words: [`World::visit_state`] walks every field in a fixed order, for
//! [`World::save`], [`World::load`] and the word count; [`World::checksum`] digests it.

use crate::checkpoint::{CountWords, LoadFrom, SaveTo, StateVisitor};
use crate::hertz_mindlin::ContactLaw;
use crate::neighbors::{lists, size_class};
use crate::particles::{CHECKPOINT_ORDER, LAST, NC};
use crate::{AxisControl, Backend, Cell, ConfigError, Damping, Real, StabilityPolicy, TimeStep};

use super::{World, CHECKPOINT_MAGIC};

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> World<R, N, P, B, PR> {
    /// Walks every field of the state in a fixed order (see [`crate::checkpoint`]). With a
    /// loading visitor the world is overwritten; call [`Self::load`] rather than this.
    pub fn visit_state<V: StateVisitor>(&mut self, v: &mut V) -> Result<(), ConfigError> {
        fn w64<V: StateVisitor>(v: &mut V, x: &mut u64) {
            v.word(x);
        }
        fn wf<V: StateVisitor>(v: &mut V, x: &mut f64) {
            let mut w = x.to_bits();
            v.word(&mut w);
            *x = f64::from_bits(w);
        }
        fn wr<R: Real, V: StateVisitor>(v: &mut V, x: &mut R) {
            let mut w = x.to_bits_u64();
            v.word(&mut w);
            *x = R::from_bits_u64(w);
        }
        fn wu<V: StateVisitor>(v: &mut V, x: &mut usize) {
            let mut w = *x as u64;
            v.word(&mut w);
            *x = usize::try_from(w).unwrap_or(usize::MAX);
        }
        fn wb<V: StateVisitor>(v: &mut V, x: &mut bool) {
            let mut w = u64::from(*x);
            v.word(&mut w);
            *x = w != 0;
        }
        let bad = ConfigError::NonFinite("checkpoint");
        let mut header =
            [CHECKPOINT_MAGIC, N as u64, P as u64, R::BYTES as u64, u64::from(B::NAME == "micromath"), PR as u64];
        let expect = header;
        for h in header.iter_mut() {
            w64(v, h);
        }
        if v.failed() || header != expect {
            return Err(bad);
        }
        wu(v, &mut self.p.n);
        if self.p.n > N {
            return Err(bad);
        }
        let n = self.p.n;
        {
            let p = &mut self.p;
            // component by component, in the order of the earlier structure-of-arrays layout
            // (so the format does not depend on how the arrays are grouped)
            for &(group, k) in &CHECKPOINT_ORDER {
                for i in 0..n {
                    let x = match group {
                        0 => &mut p.sr[i][k],
                        1 => &mut p.um[i][k],
                        2 => &mut p.wi[i][k],
                        _ => &mut p.ft[i][k],
                    };
                    wr(v, x);
                }
            }
            for x in p.rf[..n].iter_mut() {
                v.word(x);
            }
            // the contact counts as integers
            for f in p.ft[..n].iter_mut() {
                let mut w = f[NC].to_f64() as u64;
                v.word(&mut w);
                f[NC] = R::from_f64(w.min(u64::from(u16::MAX)) as f64);
            }
        }
        wu(v, &mut self.nb.len);
        if self.nb.len > P {
            return Err(bad);
        }
        let len = self.nb.len;
        for e in self.nb.end[..n].iter_mut() {
            let mut w = u64::from(*e);
            v.word(&mut w);
            *e = u32::try_from(w).unwrap_or(u32::MAX);
        }
        for q in 0..len {
            let mut w = u64::from(self.nb.j[q]);
            v.word(&mut w);
            self.nb.j[q] = u32::try_from(w).unwrap_or(u32::MAX);
            wr(v, &mut self.nb.hx[q]);
            wr(v, &mut self.nb.hy[q]);
            wr(v, &mut self.nb.hz[q]);
            if PR > 0 {
                let mut m = self.nb.roll(q);
                for x in m.iter_mut() {
                    wr(v, x);
                }
                self.nb.set_roll(q, m);
            }
        }
        for m in [&mut self.cell.h, &mut self.cell.h0, &mut self.cell.f, &mut self.h_ref] {
            for x in m.iter_mut().flatten() {
                wf(v, x);
            }
        }
        w64(v, &mut self.cell.flips);
        for x in self.cell.basis.iter_mut().flatten() {
            let mut w = u64::from(*x as u32);
            v.word(&mut w);
            *x = w as u32 as i32;
        }
        let f = &mut self.flow;
        for x in f.rates.iter_mut().chain(f.shear.iter_mut()).chain(f.spin.iter_mut()) {
            wf(v, x);
        }
        for k in 0..6 {
            wf(v, &mut self.servo[k].integral);
            wb(v, &mut self.converged[k]);
        }
        let st = &mut self.stats;
        for x in st.modulus.iter_mut().chain(st.diag.iter_mut()).chain(st.shear.iter_mut()) {
            wf(v, x);
        }
        for x in st.shear_modulus.iter_mut() {
            wf(v, x);
        }
        let c = &mut self.control;
        for a in c.axes.iter_mut().chain(c.shear.iter_mut()) {
            let (mut tag, mut x, mut y) = match *a {
                AxisControl::Rate(r) => (0u64, r, 0.0),
                AxisControl::Stress { target, max_rate } => (1u64, target, max_rate),
            };
            w64(v, &mut tag);
            wf(v, &mut x);
            wf(v, &mut y);
            *a = if tag == 0 { AxisControl::Rate(x) } else { AxisControl::Stress { target: x, max_rate: y } };
        }
        for x in c.spin.iter_mut() {
            wf(v, x);
        }
        let (mut tag, mut mean, mut b) = c.path.map_or((0u64, 0.0, 0.0), |p| (1, p.mean, p.b));
        w64(v, &mut tag);
        wf(v, &mut mean);
        wf(v, &mut b);
        c.path = (tag != 0).then_some(crate::StressPath { mean, b });
        let pr = &mut self.params;
        wf(v, &mut pr.material.poisson);
        wf(v, &mut pr.material.friction);
        wf(v, &mut pr.material.rolling_friction);
        wf(v, &mut pr.material.restitution);
        let (mut tag, mut d) = match pr.damping {
            Damping::Ratio(x) => (0u64, x),
            Damping::Coefficient(a) => (1u64, a),
        };
        w64(v, &mut tag);
        wf(v, &mut d);
        pr.damping = if tag == 0 { Damping::Ratio(d) } else { Damping::Coefficient(d) };
        let (mut tag, mut d) = match pr.time_step {
            TimeStep::Absolute(dt) => (0u64, dt),
            TimeStep::FractionOfPaper(f) => (1u64, f),
            TimeStep::Adaptive { safety } => (2u64, safety),
        };
        w64(v, &mut tag);
        wf(v, &mut d);
        pr.time_step = match tag {
            0 => TimeStep::Absolute(d),
            1 => TimeStep::FractionOfPaper(d),
            _ => TimeStep::Adaptive { safety: d },
        };
        let mut pol = u64::from(pr.policy == StabilityPolicy::Rigorous);
        w64(v, &mut pol);
        pr.policy = if pol == 0 { StabilityPolicy::Paper } else { StabilityPolicy::Rigorous };
        wf(v, &mut pr.skin);
        wf(v, &mut pr.servo.relaxation);
        wf(v, &mut pr.servo.integral_ratio);
        wf(v, &mut pr.flip_tilt);
        wb(v, &mut pr.damp_rotations);
        wf(v, &mut pr.local_damping);
        for x in [
            &mut self.dt,
            &mut self.dt_prev,
            &mut self.alpha,
            &mut self.stats.omega_b,
            &mut self.boundary_work,
            &mut self.damping_loss,
            &mut self.friction_loss,
            &mut self.mindlin_loss,
            &mut self.rolling_loss,
            &mut self.time,
            &mut self.r_min,
            &mut self.r_max,
            &mut self.vol_particles,
        ] {
            wf(v, x);
        }
        wu(v, &mut self.stats.contacts);
        wu(v, &mut self.stats.sliding);
        w64(v, &mut self.step);
        wb(v, &mut self.ready);
        wb(v, &mut self.heuristic_unsafe);
        let mut band = u64::from(self.margin_band);
        w64(v, &mut band);
        self.margin_band = u8::try_from(band).unwrap_or(0);
        if v.failed() {
            return Err(bad);
        }
        Ok(())
    }

    /// Number of 64-bit words [`Self::save`] writes for the current state.
    pub fn state_words(&mut self) -> usize {
        let mut c = CountWords::default();
        let _ = self.visit_state(&mut c);
        c.0
    }

    /// Saves the complete state into `buf`; returns the words written, or `None` if `buf` is
    /// shorter than [`Self::state_words`].
    pub fn save(&mut self, buf: &mut [u64]) -> Option<usize> {
        let mut s = SaveTo::new(buf);
        self.visit_state(&mut s).ok()?;
        s.finish()
    }

    /// Restores a state saved by [`Self::save`] from a world of the same type. The result is
    /// validated; on `Err` this world is left in an unspecified (but memory-safe, finite-size)
    /// state and must be discarded.
    pub fn load(&mut self, words: &[u64]) -> Result<(), ConfigError> {
        let bad = ConfigError::NonFinite("checkpoint");
        self.visit_state(&mut LoadFrom::new(words))?;
        self.params.validate()?;
        Self::rolling_capacity(&self.params)?;
        self.control.validate()?;
        Cell::from_matrix(self.cell.h)?;
        Cell::from_matrix(self.cell.h0)?;
        Cell::from_matrix(self.cell.f)?;
        let n = self.p.n;
        let mut prev = 0u32;
        for i in 0..n {
            let e = self.nb.end[i];
            if e < prev || e as usize > self.nb.len {
                return Err(bad);
            }
            let ci = size_class(self.p.sr[i][LAST].to_f64());
            for q in prev as usize..e as usize {
                let j = self.nb.j[q] as usize;
                if j >= n || !lists(ci, i, size_class(self.p.sr[j][LAST].to_f64()), j) {
                    return Err(bad);
                }
            }
            prev = e;
            let r = self.p.sr[i][LAST];
            if !(r > R::ZERO && r.is_finite()) {
                return Err(bad);
            }
        }
        if n > 0 && prev as usize != self.nb.len {
            return Err(bad);
        }
        self.nb.empty_rows_from(n);
        self.law = ContactLaw::new(&self.params.material);
        self.frictional = self.params.material.is_frictional();
        self.rolling = self.params.material.has_rolling_resistance();
        self.poisoned = None;
        Ok(())
    }

    /// A 64-bit FNV-1a digest of the full state's bits (cell, step, positions, velocities,
    /// spins, pair list and histories, with the rolling histories when there is rolling
    /// resistance), for determinism checks.
    pub fn checksum(&self) -> u64 {
        let mut hsh = crate::checkpoint::Digest::new();
        hsh.word(self.p.n as u64);
        hsh.word(self.step);
        // a box by its sides (the digest of a box-only kernel), any other cell by all of h
        if crate::mat3::is_diagonal(&self.cell.h) {
            for x in self.cell.sides() {
                hsh.word(x.to_bits());
            }
        } else {
            for x in self.cell.h.iter().flatten() {
                hsh.word(x.to_bits());
            }
        }
        let p = &self.p;
        for i in 0..p.n {
            for v in [
                p.sr[i][0], p.sr[i][1], p.sr[i][2], p.um[i][0], p.um[i][1], p.um[i][2], p.wi[i][0], p.wi[i][1],
                p.wi[i][2],
            ] {
                hsh.word(v.to_bits_u64());
            }
        }
        for q in 0..self.nb.len {
            hsh.word(u64::from(self.nb.j[q]));
            for v in [self.nb.hx[q], self.nb.hy[q], self.nb.hz[q]] {
                hsh.word(v.to_bits_u64());
            }
            if self.rolls() {
                for v in self.nb.roll(q) {
                    hsh.word(v.to_bits_u64());
                }
            }
        }
        hsh.finish()
    }
}
