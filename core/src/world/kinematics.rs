//! Kinematics of a step: the centred-damping leapfrog update of one particle ([`advance`], the
//! only place it is written), the dry run that refuses a step before anything is written, and
//! the commit of the new velocities, spins and positions.

use crate::metric::Metric;
use crate::neighbors::PositionView;
use crate::particles::{Particles, LAST, T};
use crate::{Backend, Leapfrog, LocalDamping, Real, StepError};

use super::World;

/// A 3×3 matrix in the working precision.
pub(super) type Mat3R<R> = [[R; 3]; 3];

/// Integration constants shared by the dry run and the commit.
#[derive(Debug, Clone, Copy)]
pub(super) struct Kin<R> {
    /// the leapfrog's constants at this step's Δt̃ and α̃
    pub(super) lf: Leapfrog<R>,
    /// the same for the spins: undamped unless [`crate::Params::damp_rotations`]
    pub(super) lf_spin: Leapfrog<R>,
    /// 1 when the spins are damped, else 0: the weight of Ĩ|ω̄|² in the damping loss
    pub(super) damp_spin: f64,
    /// the local damping of the forces and torques (α_l = 0: none)
    pub(super) local: LocalDamping<R>,
    /// 2/(h_old + h_new) per axis, and 0 in the padding lane (a box)
    pub(super) inv_h: [R; 4],
    /// ((h_old + h_new)/2)⁻¹ (a general cell)
    pub(super) inv_m: [[R; 3]; 3],
    /// the re-mapping of fractional positions by a flip of the cell this step
    pub(super) flip: Option<[[R; 3]; 3]>,
    /// exp(W·Δt̃) of a spinning cell and its transpose: velocities and spins turn with it
    /// (a general cell)
    pub(super) turn: Option<(Mat3R<R>, Mat3R<R>)>,
    /// the scene has friction (spins move)
    pub(super) frictional: bool,
}

#[derive(Debug, Clone, Copy)]
struct Advanced<R> {
    /// ũ (3) and 1/m̃
    u: [R; 4],
    /// ω̃ (3) and 1/Ĩ
    w: [R; 4],
    /// s (3) and r̃
    s: [R; 4],
    /// L1 norm of the translation this step (L0)
    du: R,
    /// L1 norm of the surface displacement by spin this step (L0)
    spin_du: R,
    /// the velocity and spin at the start of the step, turned with a spinning cell
    u0: [R; 4],
    w0: [R; 4],
    /// the local damping's change of the acceleration and of the angular acceleration
    /// (a_damped − a, in the frame of `u`)
    ud: [R; 4],
    wd: [R; 4],
}

/// t·v on the first three lanes (the fourth carried through).
#[inline(always)]
fn turned<R: Real>(t: &[[R; 3]; 3], v: [R; 4]) -> [R; 4] {
    [
        t[0][0] * v[0] + t[0][1] * v[1] + t[0][2] * v[2],
        t[1][0] * v[0] + t[1][1] * v[1] + t[1][2] * v[2],
        t[2][0] * v[0] + t[2][1] * v[1] + t[2][2] * v[2],
        v[LAST],
    ]
}

impl<R: Real> Advanced<R> {
    /// The step may be taken for this particle: finite velocity and spin, and neither its
    /// translation nor the surface motion of its spin beyond `limit` (R̃_min). `&`, not `&&`,
    /// so that it is branch-free in the dry run; `x <= limit` is false for NaN.
    #[inline(always)]
    fn acceptable(&self, limit: R) -> bool {
        finite3(self.u) & finite3(self.w) & (self.du <= limit) & (self.spin_du <= limit)
    }
}

/// The first three lanes of a group are finite (`&`: branch-free).
#[inline(always)]
fn finite3<R: Real>(v: [R; 4]) -> bool {
    v[0].is_finite() & v[1].is_finite() & v[2].is_finite()
}

/// s − ⌊s⌋ in [0, 1), for any finite s (after a flip's re-mapping).
#[inline(always)]
fn wrap_any<R: Real>(s: R) -> R {
    let f = R::from_f64(libm::floor(s.to_f64()));
    let s = s - f;
    if s >= R::ONE || s < R::ZERO {
        R::ZERO
    } else {
        s
    }
}

#[inline(always)]
fn wrap01<R: Real>(s: R) -> R {
    // three selects, no branch (so that the loops calling it vectorise); a step moves a
    // particle by less than half a side, so s ∈ (−½, 3/2) here. The last select catches
    // s = −ε, for which s + 1 rounds to 1.
    let s = if s >= R::ONE { s - R::ONE } else { s };
    let s = if s < R::ZERO { s + R::ONE } else { s };
    if s >= R::ONE {
        R::ZERO
    } else {
        s
    }
}

/// The leapfrog update of particle i (the only place it is written: the dry run, the
/// rebuild's predicted positions and the commit all call it, so they agree bit for bit).
#[inline(always)]
fn advance<R: Real, const N: usize, const G: bool>(p: &Particles<R, N>, k: &Kin<R>, i: usize) -> Advanced<R> {
    match (k.frictional, k.local.alpha > R::ZERO) {
        (true, true) => advance_with::<R, N, true, true, G>(p, k, i),
        (true, false) => advance_with::<R, N, true, false, G>(p, k, i),
        (false, true) => advance_with::<R, N, false, true, G>(p, k, i),
        (false, false) => advance_with::<R, N, false, false, G>(p, k, i),
    }
}

/// [`advance`] with the frictional and the local-damping switches known at compile time (no
/// branch in the loops; without local damping the kick is the undamped one, no arithmetic
/// spent on a factor of 1).
#[inline(always)]
fn advance_with<R: Real, const N: usize, const FRICTION: bool, const LOCAL: bool, const G: bool>(
    p: &Particles<R, N>,
    k: &Kin<R>,
    i: usize,
) -> Advanced<R> {
    // whole groups of four, the last lane carrying 1/m̃, 1/Ĩ or r̃ through unchanged, so that
    // each line is one vector operation on the group (the padding lane's arithmetic is
    // discarded by the selects)
    let (um, ft, sr) = (p.um[i], p.ft[i], p.sr[i]);
    let wi = p.wi[i];
    // the fluctuation velocity and the relative spin, kicked in the cell's old frame, turn
    // with a spinning cell (so that a rigid rotation of the whole cell changes nothing)
    let turn = if G { k.turn.as_ref().map(|t| &t.0) } else { None };
    let im = um[LAST];
    let mut u = [R::ZERO; 4];
    let mut s = [R::ZERO; 4];
    let mut du = R::ZERO;
    let mut ud = [R::ZERO; 4];
    if G {
        // a general cell: ds = ((h_old + h_new)/2)⁻¹·Δx, then a flip's re-mapping; in a
        // spinning cell Δx takes the mean of the new velocity in the new and the old frame,
        // ½·(I + exp(W·Δt̃)ᵀ)·u, so that a rigid rotation moves nothing relative to the cell
        let mut d = [R::ZERO; 3];
        for c in 0..4 {
            let a = ft[c] * im;
            let ad = if LOCAL { k.local.damped(um[c], a) } else { a };
            ud[c] = ad - a;
            let uc = k.lf.kick(um[c], ad);
            u[c] = if c == LAST { um[c] } else { uc };
        }
        if let Some(t) = turn {
            u = turned(t, u);
            ud = turned(t, ud);
        }
        let v = match &k.turn {
            Some((_, back)) => {
                let b = turned(back, u);
                [0, 1, 2].map(|c| (u[c] + b[c]) * R::HALF)
            }
            None => [u[0], u[1], u[2]],
        };
        for c in 0..3 {
            d[c] = k.lf.dt * v[c];
            du += d[c].abs();
        }
        let g = &k.inv_m;
        for c in 0..3 {
            s[c] = wrap01(sr[c] + (g[c][0] * d[0] + g[c][1] * d[1] + g[c][2] * d[2]));
        }
        s[LAST] = sr[LAST];
        if let Some(t) = &k.flip {
            let s0 = [s[0], s[1], s[2]];
            for c in 0..3 {
                s[c] = wrap_any(t[c][0] * s0[0] + t[c][1] * s0[1] + t[c][2] * s0[2]);
            }
        }
    } else {
        for c in 0..4 {
            let a = ft[c] * im;
            let ad = if LOCAL { k.local.damped(um[c], a) } else { a };
            ud[c] = ad - a;
            let uc = k.lf.kick(um[c], ad);
            let d = k.lf.dt * uc;
            let sc = wrap01(sr[c] + d * k.inv_h[c]);
            u[c] = if c == LAST { um[c] } else { uc };
            s[c] = if c == LAST { sr[c] } else { sc };
            if c != LAST {
                du += d.abs();
            }
        }
    }
    let (w, spin_du, wd) = if FRICTION {
        let ii = wi[LAST];
        let mut w = [R::ZERO; 4];
        let mut wd = [R::ZERO; 4];
        let mut sum = R::ZERO;
        for c in 0..4 {
            let b = ft[T + c] * ii;
            let bd = if LOCAL { k.local.damped(wi[c], b) } else { b };
            wd[c] = bd - b;
            let wc = k.lf_spin.kick(wi[c], bd);
            w[c] = if c == LAST { wi[c] } else { wc };
            if c != LAST {
                sum += wc.abs();
            }
        }
        (w, sum * sr[LAST] * k.lf.dt, wd)
    } else {
        (wi, R::ZERO, [R::ZERO; 4])
    };
    let (w, u0, w0, wd) = match turn {
        Some(t) if FRICTION => (turned(t, w), turned(t, um), turned(t, wi), turned(t, wd)),
        Some(t) => (w, turned(t, um), turned(t, wi), wd),
        None => (w, um, wi, wd),
    };
    Advanced { u, w, s, du, spin_du, u0, w0, ud, wd }
}

/// The particles' positions as they are.
pub(super) struct Current<'a, R, const N: usize>(pub(super) &'a Particles<R, N>);

impl<R: Real, const N: usize> PositionView<R> for Current<'_, R, N> {
    #[inline(always)]
    fn s(&self, i: usize) -> [R; 3] {
        [self.0.sr[i][0], self.0.sr[i][1], self.0.sr[i][2]]
    }
    #[inline(always)]
    fn r(&self, i: usize) -> R {
        self.0.sr[i][LAST]
    }
}

/// The particles' positions after the step `Kin` describes (for the rebuild before the commit).
pub(super) struct Predicted<'a, R, const N: usize, const G: bool>(
    pub(super) &'a Particles<R, N>,
    pub(super) &'a Kin<R>,
);

impl<R: Real, const N: usize, const G: bool> PositionView<R> for Predicted<'_, R, N, G> {
    #[inline(always)]
    fn s(&self, i: usize) -> [R; 3] {
        let s = advance::<R, N, G>(self.0, self.1, i).s;
        [s[0], s[1], s[2]]
    }
    #[inline(always)]
    fn r(&self, i: usize) -> R {
        self.0.sr[i][LAST]
    }
}

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> World<R, N, P, B, PR> {
    /// The kinematics of the step, computed without writing anything: refuses non-finite
    /// velocities or spins and particles moving more than R̃_min, and returns the largest
    /// squared (Euclidean) displacement from the neighbour reference and the largest L1 step
    /// of any particle. One branch-free loop, so that it vectorises; the first offending
    /// particle is found by a second, scalar scan only when one exists.
    #[inline(always)]
    pub(super) fn dry_run<const G: bool>(&self, kin: &Kin<R>, hr: &Metric<R, G>) -> Result<(R, R), StepError> {
        if kin.frictional {
            self.dry_run_local::<true, G>(kin, hr)
        } else {
            self.dry_run_local::<false, G>(kin, hr)
        }
    }

    #[inline(always)]
    fn dry_run_local<const FRICTION: bool, const G: bool>(
        &self,
        kin: &Kin<R>,
        hr: &Metric<R, G>,
    ) -> Result<(R, R), StepError> {
        if kin.local.alpha > R::ZERO {
            self.dry_run_with::<FRICTION, true, G>(kin, hr)
        } else {
            self.dry_run_with::<FRICTION, false, G>(kin, hr)
        }
    }

    #[inline(always)]
    fn dry_run_with<const FRICTION: bool, const LOCAL: bool, const G: bool>(
        &self,
        kin: &Kin<R>,
        hr: &Metric<R, G>,
    ) -> Result<(R, R), StepError> {
        let n = self.p.n.min(N);
        let limit = R::from_f64(self.r_min);
        // maxima of values ≥ 0 taken on their bit patterns (the order of IEEE numbers ≥ 0 is
        // that of their bits), which vectorises where a float max reduction does not
        let (mut bad, mut md, mut mu) = (false, 0u64, 0u64);
        for i in 0..n {
            let a = advance_with::<R, N, FRICTION, LOCAL, G>(&self.p, kin, i);
            bad |= !a.acceptable(limit);
            md = md.max(self.p.displacement2_from_reference(i, a.s, hr).to_bits_u64());
            mu = mu.max(a.du.to_bits_u64());
        }
        if bad {
            return Err(self.first_refusal::<G>(kin));
        }
        Ok((R::from_bits_u64(md), R::from_bits_u64(mu)))
    }

    /// The refusal of the first particle (in index order) whose step the dry run rejects:
    /// the same test, [`Advanced::acceptable`], then which part of it failed.
    #[cold]
    fn first_refusal<const G: bool>(&self, kin: &Kin<R>) -> StepError {
        let limit = R::from_f64(self.r_min);
        for i in 0..self.p.n.min(N) {
            let a = advance::<R, N, G>(&self.p, kin, i);
            if a.acceptable(limit) {
                continue;
            }
            return if !finite3(a.u) {
                StepError::NonFinite { what: "velocity", particle: i }
            } else if !finite3(a.w) {
                StepError::NonFinite { what: "spin", particle: i }
            } else if a.du > limit || !a.du.is_finite() {
                StepError::TooFast { particle: i, displacement: a.du.to_f64(), limit: self.r_min }
            } else {
                StepError::TooFast { particle: i, displacement: a.spin_du.to_f64(), limit: self.r_min }
            };
        }
        // unreachable when called after a failed dry run (same function, same bits); a
        // typed error rather than a panic all the same
        StepError::NonFinite { what: "velocity", particle: 0 }
    }

    /// Writes the step's velocities, spins and positions; returns the damping power over the
    /// particles when `damped` (α̃ > 0 or α_l > 0), for the damping loss:
    /// Σ α̃·(m̃|ū|² + Ĩ|ω̄|²) − m̃·Δa·ū − Ĩ·Δb·ω̄, ū, ω̄ the step's mean velocity and spin (the
    /// spin's mass term only when the spins are damped), Δa, Δb the local damping's change of
    /// the accelerations ([`crate::local_damping`]). The terms go through the stability
    /// weights `ft[LAST]` as scratch (dead until the force pass that follows rewrites them),
    /// so that the loop is a pure map and vectorises; the sum is then taken in index order,
    /// in `f64`.
    #[inline(always)]
    pub(super) fn commit_kinematics<const G: bool>(&mut self, kin: &Kin<R>, damped: bool, alpha: f64) -> f64 {
        // local damping is always booked (`damped` is then true)
        match (damped, kin.frictional, kin.local.alpha > R::ZERO) {
            (true, true, true) => self.commit_with::<true, true, true, G>(kin, alpha),
            (true, false, true) => self.commit_with::<true, false, true, G>(kin, alpha),
            (true, true, false) => self.commit_with::<true, true, false, G>(kin, alpha),
            (true, false, false) => self.commit_with::<true, false, false, G>(kin, alpha),
            (false, true, _) => self.commit_with::<false, true, false, G>(kin, alpha),
            (false, false, _) => self.commit_with::<false, false, false, G>(kin, alpha),
        }
    }

    #[inline(always)]
    fn commit_with<const DAMPED: bool, const FRICTION: bool, const LOCAL: bool, const G: bool>(
        &mut self,
        kin: &Kin<R>,
        alpha: f64,
    ) -> f64 {
        let n = self.p.n.min(N);
        let p = &mut self.p;
        for i in 0..n {
            let a = advance_with::<R, N, FRICTION, LOCAL, G>(p, kin, i);
            if DAMPED {
                let r = p.sr[i][LAST].to_f64();
                let mean = Leapfrog::<R>::mean;
                let (u0, w0) = (a.u0, a.w0);
                let ub = [mean(u0[0], a.u[0]), mean(u0[1], a.u[1]), mean(u0[2], a.u[2])];
                let wb = [mean(w0[0], a.w[0]), mean(w0[1], a.w[1]), mean(w0[2], a.w[2])];
                let dot = |x: [R; 3], y: [R; 4]| (x[0] * y[0] + x[1] * y[1] + x[2] * y[2]).to_f64();
                let u2 = dot(ub, [ub[0], ub[1], ub[2], R::ZERO]);
                let w2 = dot(wb, [wb[0], wb[1], wb[2], R::ZERO]);
                let (m, inertia) = (crate::sphere_mass(r), crate::sphere_inertia(r));
                let mass = alpha * (m * u2 + inertia * (w2 * kin.damp_spin));
                let local = if LOCAL { m * dot(ub, a.ud) + inertia * dot(wb, a.wd) } else { 0.0 };
                p.ft[i][LAST] = R::from_f64(mass - local);
            }
            p.um[i] = a.u;
            p.wi[i] = a.w;
            p.sr[i] = a.s;
        }
        let mut damp = 0.0f64;
        if DAMPED {
            for i in 0..n {
                damp += p.ft[i][LAST].to_f64();
            }
        }
        damp
    }
}
