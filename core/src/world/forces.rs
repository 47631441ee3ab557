//! The force pass: the walk of the neighbour list, the batches of touching pairs gathered,
//! evaluated by [`crate::batch`] and added back in list order, and the listed pairs apart
//! (their history dropped, their possible contact entered in the stability bound).

use crate::batch::{Batch, PassConsts, LANES};
use crate::control::{affine_modulus_term, affine_shear_modulus_term, SHEAR_AXES};
use crate::metric::{Affine, Metric};
use crate::neighbors::PositionView;
use crate::particles::{LAST, NC, T};
use crate::{stability, AxisControl, Backend, Real, Vec3};

use super::kinematics::Current;
use super::{Stats, World};

/// Sums of one force pass, accumulated in list order.
#[derive(Debug, Clone, Copy, Default)]
struct PassSums<R> {
    /// Σ −f_k·d_k per axis (the diagonal stress times the volume)
    sd: [R; 3],
    /// the affine modulus times the volume, per axis (only while a servo runs)
    md: [R; 3],
    /// −Σ (f_i·d_j + f_j·d_i)/2 of yz, xz, xy (a general cell only)
    so: [R; 3],
    /// the affine shear moduli times the volume (only while a shear servo runs)
    ms: [R; 3],
    contacts: usize,
    sliding: usize,
    friction: R,
    mindlin: R,
    /// rolling at the cap (with rolling resistance)
    rolling: R,
    /// the contact dashpots' work (with dashpots)
    viscous: R,
}

/// Listed pairs found apart by the force pass's walk, handled [`LANES`] at a time.
struct Gap<R> {
    len: usize,
    slot: [u32; LANES],
    pi: [u32; LANES],
    pj: [u32; LANES],
    /// branch vector and |d|²
    d: [[R; 4]; LANES],
}

impl<R: Real> Gap<R> {
    fn new() -> Self {
        Self { len: 0, slot: [0; LANES], pi: [0; LANES], pj: [0; LANES], d: [[R::ZERO; 4]; LANES] }
    }
}

/// `a[AT..AT + 4] += v` (AT is 0 or 4), written as one operation on the group so that it
/// vectorises.
#[inline(always)]
fn add4<R: Real, const AT: usize>(a: &mut [R; 8], v: [R; 4]) {
    const { assert!(AT == 0 || AT == T) };
    for c in 0..4 {
        a[AT + c] += v[c];
    }
}

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> World<R, N, P, B, PR> {
    /// Evaluates every contact at the current positions; `dt_hist` is the step over which
    /// the tangential displacement is integrated (0 for the initial evaluation); `approach`
    /// is a cheap upper estimate of how much closer any listed pair can come during the next
    /// step of `dt_next` (L0), used to skip pairs that cannot touch.
    ///
    /// The list is walked row by row; a touching pair goes into the batch, a pair apart into
    /// the gap buffer. A full gap buffer is handled by [`Self::gaps`] (the pairs lose their
    /// history, and enter the bound if they may touch next step); a full batch is completed
    /// by [`Self::gather`], evaluated and added to the particles by [`Self::flush`].
    #[inline(always)]
    pub(super) fn force_pass<const G: bool>(&mut self, dt_hist: R, dt_next: R, approach: R) {
        let n = self.p.n;
        let h = Metric::<R, G>::new(&self.cell.h);
        // the flow of the cell: stretching and turn of the histories
        let aff = Affine::<R, G>::new(&self.flow, dt_hist.to_f64());
        let law = self.law;
        {
            let p = &mut self.p;
            for i in 0..n {
                p.ft[i] = [R::ZERO; 8];
            }
            if law.damped() {
                for i in 0..n {
                    p.wd[i] = R::ZERO;
                }
            }
        }
        let servo = self.control.axes.iter().any(|a| matches!(a, AxisControl::Stress { .. }));
        let shear_servo = G && self.control.shear.iter().any(|a| matches!(a, AxisControl::Stress { .. }));
        let consts = PassConsts { law, dt_hist, dt_next };
        let mut acc = PassSums::<R>::default();
        let mut batch = Batch::<R>::new();
        let mut gap = Gap::<R>::new();
        for i in 0..n {
            let (a, b) = self.nb.row(i);
            let p = &self.p;
            let si = Current(p).s(i);
            let ri = p.sr[i][LAST];
            for q in a..b {
                // branch-free: the pair is written to both the batch and the gap buffer, and
                // only the count of the one it belongs to moves on (which of the two it is
                // follows the packing's geometry, and a branch on it was mispredicted often)
                let j = self.nb.j[q] as usize;
                let sj = self.p.sr[j];
                let d = h.branch(si, [sj[0], sj[1], sj[2]]);
                let d2 = d.norm2();
                let rj = sj[LAST];
                let rsum = ri + rj;
                // (a NaN distance goes to the batch, which refuses it as a contact)
                let apart = d2 >= rsum * rsum;
                let l = batch.len;
                batch.slot[l] = q as u32;
                batch.pi[l] = i as u32;
                batch.pj[l] = j as u32;
                batch.dx[l] = d.x;
                batch.dy[l] = d.y;
                batch.dz[l] = d.z;
                batch.d2[l] = d2;
                batch.ri[l] = ri;
                batch.rj[l] = rj;
                batch.len = l + usize::from(!apart);
                let m = gap.len;
                gap.slot[m] = q as u32;
                gap.pi[m] = i as u32;
                gap.pj[m] = j as u32;
                gap.d[m] = [d.x, d.y, d.z, d2];
                gap.len = m + usize::from(apart);
                if batch.len == LANES {
                    self.flush(&mut batch, &consts, (servo, shear_servo), approach, &aff, &mut acc);
                }
                if gap.len == LANES {
                    self.gaps(&mut gap, approach, dt_next, &aff);
                }
            }
        }
        if gap.len > 0 {
            self.gaps(&mut gap, approach, dt_next, &aff);
        }
        if batch.len > 0 {
            self.flush(&mut batch, &consts, (servo, shear_servo), approach, &aff, &mut acc);
        }
        let PassSums { sd, md, so, ms, contacts, sliding, friction, mindlin, rolling, viscous } = acc;
        let inv_v = 1.0 / self.cell.volume();
        let mut s = Stats::default();
        for k in 0..3 {
            s.diag[k] = sd[k].to_f64() * inv_v;
            s.modulus[k] = md[k].to_f64() * inv_v;
            s.shear[k] = so[k].to_f64() * inv_v;
            s.shear_modulus[k] = ms[k].to_f64() * inv_v;
        }
        s.omega_b = self.contact_bound(law.damped());
        self.damping_loss += viscous.to_f64();
        s.contacts = contacts;
        s.sliding = sliding;
        self.friction_loss += friction.to_f64();
        self.mindlin_loss += mindlin.to_f64();
        if self.rolls() {
            self.rolling_loss += rolling.to_f64();
        }
        self.stats = s;
    }

    /// ω̃_b from the rows of the last force pass: √(max_i W_i), or with dashpots
    /// max_i [`crate::dashpot::equivalent_frequency`] of W_i and s·V_i, s = √(1 + α_l) (so that
    /// [`Self::omega_bound`]'s factor s for the local damping scales both rows by 1 + α_l).
    fn contact_bound(&self, damped: bool) -> f64 {
        let p = &self.p;
        if !damped {
            let mut wmax = R::ZERO;
            for i in 0..p.n {
                wmax = wmax.max(p.ft[i][LAST]);
            }
            return crate::math::sqrt64(wmax.to_f64());
        }
        let s = crate::local_damping::frequency_factor(self.params.local_damping);
        let mut omega = 0.0f64;
        for i in 0..p.n {
            omega = omega.max(crate::dashpot::equivalent_frequency(p.ft[i][LAST].to_f64(), s * p.wd[i].to_f64()));
        }
        omega
    }

    /// A listed pair that does not touch: its history (if any) is dropped, and if it may
    /// touch during the next step its stiffness at the deepest overlap it can reach enters
    /// the stability bound.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn apart<const G: bool>(
        &mut self,
        q: usize,
        i: usize,
        j: usize,
        d: Vec3<R>,
        d2: R,
        approach: R,
        dt_next: R,
        aff: &Affine<R, G>,
    ) {
        let frictional = self.frictional;
        if frictional {
            self.nb.hx[q] = R::ZERO;
            self.nb.hy[q] = R::ZERO;
            self.nb.hz[q] = R::ZERO;
        }
        let rolling = self.rolls();
        if rolling {
            self.nb.set_roll(q, [R::ZERO; 3]);
        }
        let p = &mut self.p;
        let (ri, rj) = (p.sr[i][LAST], p.sr[j][LAST]);
        let reach = ri + rj + approach;
        if !(approach > R::ZERO && d2 < reach * reach) {
            return;
        }
        // closing speed along the line of centres, twice over the step
        let dist = d2.sqrt_exact();
        let v = Vec3::new(p.um[j][0] - p.um[i][0], p.um[j][1] - p.um[i][1], p.um[j][2] - p.um[i][2]) + aff.relative(d);
        let closing = -(v.dot(d)) / dist;
        let dp = ri + rj + stability::next_step_approach(closing, dt_next) - dist;
        if dp > R::ZERO && dist > R::ZERO {
            let law = self.law;
            let sr = (ri * rj / (ri + rj) * dp).sqrt_exact();
            let (kn, kt) = (law.k_n(sr), if frictional { law.k_t(sr) } else { R::ZERO });
            let rot = if frictional {
                let (ai, aj) = (ri - dp * R::HALF, rj - dp * R::HALF);
                (ai * ai * p.wi[i][LAST], aj * aj * p.wi[j][LAST])
            } else {
                (R::ZERO, R::ZERO)
            };
            let inv_m = [p.um[i][LAST], p.um[j][LAST]];
            let g = [stability::end_weight(kn, kt, inv_m[0], rot.0), stability::end_weight(kn, kt, inv_m[1], rot.1)];
            let (wi, wj) = stability::contact_weights(kn, kt, inv_m, [rot.0, rot.1], g, (g[0] * g[1]).sqrt_exact());
            p.ft[i][LAST] += wi;
            p.ft[j][LAST] += wj;
            if law.damped() {
                // the dashpots at that stiffness ([`crate::dashpot`])
                let c_n = crate::dashpot::coefficient::<R, B>(law.damping, kn, inv_m[0] + inv_m[1]);
                let c_t = if frictional { c_n * law.tangential_damping } else { R::ZERO };
                let g = [
                    stability::end_weight(c_n, c_t, inv_m[0], rot.0),
                    stability::end_weight(c_n, c_t, inv_m[1], rot.1),
                ];
                let (vi, vj) =
                    stability::contact_weights(c_n, c_t, inv_m, [rot.0, rot.1], g, (g[0] * g[1]).sqrt_exact());
                p.wd[i] += vi;
                p.wd[j] += vj;
            }
            if rolling {
                let k_r = crate::rolling::rolling_stiffness(law.rolling_factor, ri * rj / (ri + rj), kn);
                let inv_i = [p.wi[i][LAST], p.wi[j][LAST]];
                let g = [
                    stability::end_weight(k_r, R::ZERO, inv_i[0], R::ZERO),
                    stability::end_weight(k_r, R::ZERO, inv_i[1], R::ZERO),
                ];
                let (wi, wj) = stability::rolling_weights(k_r, inv_i, g, (g[0] * g[1]).sqrt_exact());
                p.ft[i][LAST] += wi;
                p.ft[j][LAST] += wj;
            }
        }
    }

    /// The rest of a batch's inputs, read from the particles and the list by index: the
    /// relative velocity u_j − u_i + D·d, the inverse masses and, with friction, the spins,
    /// inverse inertias and stored tangential forces (turned with the cell).
    #[inline(always)]
    fn gather<const G: bool>(&self, batch: &mut Batch<R>, aff: &Affine<R, G>) {
        let p = &self.p;
        let frictional = self.frictional;
        for l in 0..batch.len.min(LANES) {
            let (q, i, j) = (batch.slot[l] as usize, batch.pi[l] as usize, batch.pj[l] as usize);
            let (ui, uj) = (p.um[i], p.um[j]);
            let d = Vec3::new(batch.dx[l], batch.dy[l], batch.dz[l]);
            let v = Vec3::new(uj[0], uj[1], uj[2]) - Vec3::new(ui[0], ui[1], ui[2]) + aff.relative(d);
            batch.vx[l] = v.x;
            batch.vy[l] = v.y;
            batch.vz[l] = v.z;
            batch.imi[l] = ui[LAST];
            batch.imj[l] = uj[LAST];
            if frictional {
                let (wi, wj) = (p.wi[i], p.wi[j]);
                batch.wix[l] = wi[0];
                batch.wiy[l] = wi[1];
                batch.wiz[l] = wi[2];
                batch.wjx[l] = wj[0];
                batch.wjy[l] = wj[1];
                batch.wjz[l] = wj[2];
                batch.iii[l] = wi[LAST];
                batch.iij[l] = wj[LAST];
                let [hx, hy, hz] = aff.turn([self.nb.hx[q], self.nb.hy[q], self.nb.hz[q]]);
                batch.hx[l] = hx;
                batch.hy[l] = hy;
                batch.hz[l] = hz;
                if self.rolls() {
                    let [mx, my, mz] = aff.turn(self.nb.roll(q));
                    batch.rhx[l] = mx;
                    batch.rhy[l] = my;
                    batch.rhz[l] = mz;
                }
            }
        }
    }

    /// The listed pairs of a gap buffer, which do not touch: see [`Self::apart`].
    #[inline(always)]
    fn gaps<const G: bool>(&mut self, gap: &mut Gap<R>, approach: R, dt_next: R, aff: &Affine<R, G>) {
        for m in 0..gap.len.min(LANES) {
            let (q, i, j) = (gap.slot[m] as usize, gap.pi[m] as usize, gap.pj[m] as usize);
            let [dx, dy, dz, d2] = gap.d[m];
            self.apart(q, i, j, Vec3::new(dx, dy, dz), d2, approach, dt_next, aff);
        }
        gap.len = 0;
    }

    /// Evaluates a batch of touching pairs and adds the results to the particles, the list
    /// and the sums, in batch order (the order of the list).
    #[inline(always)]
    fn flush<const G: bool>(
        &mut self,
        batch: &mut Batch<R>,
        consts: &PassConsts<R>,
        (servo, shear_servo): (bool, bool),
        approach: R,
        aff: &Affine<R, G>,
        acc: &mut PassSums<R>,
    ) {
        self.gather(batch, aff);
        match (self.frictional, self.rolls()) {
            (true, true) => batch.evaluate::<B, true, true>(consts),
            (true, false) => batch.evaluate::<B, true, false>(consts),
            _ => batch.evaluate::<B, false, false>(consts),
        }
        let frictional = self.frictional;
        let rolling = self.rolls();
        // the sums live in registers over the batch (through `acc` they would be a chain of
        // stores and reloads, one per contact)
        let PassSums {
            mut sd,
            mut md,
            mut so,
            mut ms,
            mut contacts,
            mut sliding,
            mut friction,
            mut mindlin,
            rolling: mut roll_loss,
            mut viscous,
        } = *acc;
        let damped = consts.law.damped();
        for l in 0..batch.len.min(LANES) {
            let (q, i, j) = (batch.slot[l] as usize, batch.pi[l] as usize, batch.pj[l] as usize);
            if !batch.valid[l] {
                // touching before rounding, apart after it
                let d = Vec3::new(batch.dx[l], batch.dy[l], batch.dz[l]);
                self.apart(q, i, j, d, batch.d2[l], approach, consts.dt_next, aff);
                continue;
            }
            let p = &mut self.p;
            let (fx, fy, fz) = (batch.fx[l], batch.fy[l], batch.fz[l]);
            let (wi, wj) = (batch.weight[l], batch.weight_j[l]);
            // force and weight as one group of four (x − f ≡ x + (−f) bit for bit)
            add4::<R, 0>(&mut p.ft[i], [fx, fy, fz, wi]);
            add4::<R, 0>(&mut p.ft[j], [-fx, -fy, -fz, wj]);
            if damped {
                p.wd[i] += batch.dw[l];
                p.wd[j] += batch.dw_j[l];
                viscous += batch.dloss[l];
            }
            if frictional {
                let (nx, ny, nz) = (batch.nfx[l], batch.nfy[l], batch.nfz[l]);
                let (ai, aj) = (batch.ai[l], batch.aj[l]);
                // torque and contact count
                if rolling {
                    // the rolling torque M_r on i, −M_r on j
                    let (mx, my, mz) = (batch.rhx[l], batch.rhy[l], batch.rhz[l]);
                    add4::<R, T>(&mut p.ft[i], [nx * ai + mx, ny * ai + my, nz * ai + mz, R::ONE]);
                    add4::<R, T>(&mut p.ft[j], [nx * aj - mx, ny * aj - my, nz * aj - mz, R::ONE]);
                    self.nb.set_roll(q, [mx, my, mz]);
                    roll_loss += batch.rloss[l];
                } else {
                    add4::<R, T>(&mut p.ft[i], [nx * ai, ny * ai, nz * ai, R::ONE]);
                    add4::<R, T>(&mut p.ft[j], [nx * aj, ny * aj, nz * aj, R::ONE]);
                }
                self.nb.hx[q] = batch.hx[l];
                self.nb.hy[q] = batch.hy[l];
                self.nb.hz[q] = batch.hz[l];
                friction += batch.loss[l];
                mindlin += batch.mindlin[l];
                sliding += usize::from(batch.sliding[l]);
            } else {
                p.ft[i][NC] += R::ONE;
                p.ft[j][NC] += R::ONE;
            }
            sd[0] -= fx * batch.dx[l];
            sd[1] -= fy * batch.dy[l];
            sd[2] -= fz * batch.dz[l];
            if G {
                let (f, d) = ([fx, fy, fz], [batch.dx[l], batch.dy[l], batch.dz[l]]);
                for (k, &(a, b)) in SHEAR_AXES.iter().enumerate() {
                    so[k] -= (f[a] * d[b] + f[b] * d[a]) * R::HALF;
                }
            }
            if servo || shear_servo {
                let na = [batch.nx[l], batch.ny[l], batch.nz[l]];
                for k in 0..3 {
                    md[k] += affine_modulus_term(batch.d2[l], na[k], batch.kn[l], batch.kt[l]);
                }
                if shear_servo {
                    for (k, &(a, b)) in SHEAR_AXES.iter().enumerate() {
                        ms[k] += affine_shear_modulus_term(batch.d2[l], na[a], na[b], batch.kn[l], batch.kt[l]);
                    }
                }
            }
            contacts += 1;
        }
        *acc = PassSums { sd, md, so, ms, contacts, sliding, friction, mindlin, rolling: roll_loss, viscous };
        batch.len = 0;
    }
}
