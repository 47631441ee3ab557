//! A batch of touching pairs evaluated lane by lane (the force pass's inner kernel).
//!
//! The force pass walks the neighbour list, and every pair that overlaps (|d|² < (R_i + R_j)²)
//! goes into a [`Batch`] of [`LANES`] slots: its geometry from the walk, the rest of its inputs
//! (velocities, spins, masses, stored tangential force) gathered by index once the batch is
//! full. A full batch is evaluated by
//! [`Batch::evaluate`]: the simplified Hertz–Mindlin law of [`crate::hertz_mindlin`], its
//! tangential history, torques, the energy terms and each contact's weight in the rigorous
//! stability bound ([`crate::stability`]). Every statement there is a loop over the lanes with
//! no branch, call or early exit (conditions are selects), so the compiler turns each into
//! vector instructions where the target has them; the square roots are loops of their own
//! (the correctly rounded root is an `sqrtsd`/`vsqrt` per lane). The force pass then adds the
//! results to the particles **in batch order**, the order of the neighbour list, so the sums
//! are the same on every target and every run.
//!
//! The formulas are exactly those of [`crate::hertz_mindlin::normal`],
//! [`crate::hertz_mindlin::tangential`] and, with rolling resistance,
//! [`crate::rolling::rolling`] (the unit tests there are the specification; a test below checks
//! the lanes against them).

use crate::hertz_mindlin::ContactLaw;
use crate::{Backend, Real};

/// Slots in a batch. 16 fills four AVX2 registers of `f64` or two of `f32`; the batch costs
/// ≈ 40·16 numbers of stack (5 KiB at `f64`).
pub(crate) const LANES: usize = 16;

/// Constants of one force pass.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PassConsts<R> {
    /// E*, G*, μ
    pub law: ContactLaw<R>,
    /// Δt̃ over which the tangential displacement is integrated (0 for the first evaluation)
    pub dt_hist: R,
    /// the next step Δt̃ (the stiffness growth of the stability bound)
    pub dt_next: R,
}

/// Inputs and results of up to [`LANES`] touching pairs (structure of arrays).
#[derive(Debug, Clone)]
pub(crate) struct Batch<R> {
    pub len: usize,
    // ---- inputs, written by the force pass
    /// slot in the neighbour list, and the two particles
    pub slot: [u32; LANES],
    pub pi: [u32; LANES],
    pub pj: [u32; LANES],
    /// branch vector d = x_j − x_i (minimum image) and |d|²
    pub dx: [R; LANES],
    pub dy: [R; LANES],
    pub dz: [R; LANES],
    pub d2: [R; LANES],
    pub ri: [R; LANES],
    pub rj: [R; LANES],
    /// relative velocity of the centres with the affine flow, u_j − u_i + d ⊙ ∇v
    pub vx: [R; LANES],
    pub vy: [R; LANES],
    pub vz: [R; LANES],
    pub wix: [R; LANES],
    pub wiy: [R; LANES],
    pub wiz: [R; LANES],
    pub wjx: [R; LANES],
    pub wjy: [R; LANES],
    pub wjz: [R; LANES],
    pub imi: [R; LANES],
    pub imj: [R; LANES],
    pub iii: [R; LANES],
    pub iij: [R; LANES],
    /// stored tangential force on i; replaced by the new one
    pub hx: [R; LANES],
    pub hy: [R; LANES],
    pub hz: [R; LANES],
    /// stored rolling torque on i (with rolling resistance); replaced by the new one
    pub rhx: [R; LANES],
    pub rhy: [R; LANES],
    pub rhz: [R; LANES],
    // ---- results
    /// the overlap is positive after rounding (else the pair is not a contact)
    pub valid: [bool; LANES],
    /// force on i (−f on j)
    pub fx: [R; LANES],
    pub fy: [R; LANES],
    pub fz: [R; LANES],
    /// n × F_t: the torque on i is a_i·(n × F_t), on j a_j·(n × F_t)
    pub nfx: [R; LANES],
    pub nfy: [R; LANES],
    pub nfz: [R; LANES],
    /// lever arms a = R − δ/2
    pub ai: [R; LANES],
    pub aj: [R; LANES],
    /// unit normal, and the stiffnesses (for the servo's affine modulus)
    pub nx: [R; LANES],
    pub ny: [R; LANES],
    pub nz: [R; LANES],
    pub kn: [R; LANES],
    pub kt: [R; LANES],
    /// the contact's weight in the rigorous bound at i's end, at its stiffness after the next
    /// step
    pub weight: [R; LANES],
    /// the same at j's end
    pub weight_j: [R; LANES],
    /// scratch of the weights: k_n, k_t at the deepest overlap of the next step, a²/Ĩ of i, j
    kn_grown: [R; LANES],
    kt_grown: [R; LANES],
    rot_i: [R; LANES],
    rot_j: [R; LANES],
    /// sliding work dissipated, and the Mindlin term U·Δk_t/k_t booked (with rolling
    /// resistance, plus the rolling spring's U·Δk_r/k_r)
    pub loss: [R; LANES],
    pub mindlin: [R; LANES],
    pub sliding: [bool; LANES],
    /// work dissipated by rolling at the cap (with rolling resistance)
    pub rloss: [R; LANES],
    /// with dashpots ([`crate::dashpot`]): their work over the step, and the contact's weights
    /// in the damping rows V of the bound at i's and j's ends
    pub dloss: [R; LANES],
    pub dw: [R; LANES],
    pub dw_j: [R; LANES],
    // ---- scratch
    /// the tangential velocity of j's contact point relative to i's (with friction)
    vtx: [R; LANES],
    vty: [R; LANES],
    vtz: [R; LANES],
    /// the normal dashpot's coefficient c_n
    cn: [R; LANES],
    /// the stiffness growth over the next step
    grow: [R; LANES],
    /// R* (with rolling resistance)
    rstar: [R; LANES],
    dist: [R; LANES],
    delta: [R; LANES],
    sr: [R; LANES],
    tmp: [R; LANES],
}

impl<R: Real> Batch<R> {
    pub const fn new() -> Self {
        let z = [R::ZERO; LANES];
        Self {
            len: 0,
            slot: [0; LANES],
            pi: [0; LANES],
            pj: [0; LANES],
            dx: z,
            dy: z,
            dz: z,
            d2: z,
            ri: z,
            rj: z,
            vx: z,
            vy: z,
            vz: z,
            wix: z,
            wiy: z,
            wiz: z,
            wjx: z,
            wjy: z,
            wjz: z,
            imi: z,
            imj: z,
            iii: z,
            iij: z,
            hx: z,
            hy: z,
            hz: z,
            rhx: z,
            rhy: z,
            rhz: z,
            valid: [false; LANES],
            fx: z,
            fy: z,
            fz: z,
            nfx: z,
            nfy: z,
            nfz: z,
            ai: z,
            aj: z,
            nx: z,
            ny: z,
            nz: z,
            kn: z,
            kt: z,
            weight: z,
            weight_j: z,
            kn_grown: z,
            kt_grown: z,
            rot_i: z,
            rot_j: z,
            loss: z,
            mindlin: z,
            sliding: [false; LANES],
            rloss: z,
            dloss: z,
            dw: z,
            dw_j: z,
            vtx: z,
            vty: z,
            vtz: z,
            cn: z,
            grow: z,
            rstar: z,
            dist: z,
            delta: z,
            sr: z,
            tmp: z,
        }
    }

    /// Evaluates all [`LANES`] slots (slots past `len` hold stale but finite inputs, or
    /// zeros; their results are ignored). `FRICTION` selects the frictional law (tangential
    /// history, torques); without it the tangential and rotational results are zero. `ROLL`
    /// (only with `FRICTION`) adds the rolling resistance: the torque in `rh*` and `rloss`.
    #[inline(always)]
    pub fn evaluate<B: Backend<R>, const FRICTION: bool, const ROLL: bool>(&mut self, c: &PassConsts<R>) {
        let two_thirds = R::from_f64(2.0 / 3.0);
        for l in 0..LANES {
            self.dist[l] = self.d2[l].sqrt_exact();
        }
        for l in 0..LANES {
            // n = d/|d|; coincident centres take the fixed normal +x (never NaN)
            let apart = self.d2[l] > R::ZERO;
            let inv = R::ONE / self.dist[l];
            self.nx[l] = if apart { self.dx[l] * inv } else { R::ONE };
            self.ny[l] = if apart { self.dy[l] * inv } else { R::ZERO };
            self.nz[l] = if apart { self.dz[l] * inv } else { R::ZERO };
            let dist = if apart { self.dist[l] } else { R::ZERO };
            let rsum = self.ri[l] + self.rj[l];
            let delta = rsum - dist;
            self.valid[l] = delta > R::ZERO;
            let delta = if delta > R::ZERO { delta } else { R::ZERO };
            self.delta[l] = delta;
            let r_star = self.ri[l] * self.rj[l] / rsum;
            self.sr[l] = r_star * delta;
            if ROLL {
                self.rstar[l] = r_star;
            }
        }
        for l in 0..LANES {
            self.sr[l] = B::sqrt(self.sr[l]);
        }
        for l in 0..LANES {
            let k_n = c.law.k_n(self.sr[l]);
            self.kn[l] = k_n;
            // F_n = 4/3 E* √R* δ^{3/2} = (2/3) k_n δ, repulsive: the force on i is −F_n·n
            let f_n = k_n * self.delta[l] * two_thirds;
            self.fx[l] = -(self.nx[l] * f_n);
            self.fy[l] = -(self.ny[l] * f_n);
            self.fz[l] = -(self.nz[l] * f_n);
            // closing speed along the normal (translation and affine flow)
            let vn = self.vx[l] * self.nx[l] + self.vy[l] * self.ny[l] + self.vz[l] * self.nz[l];
            self.tmp[l] = -vn;
        }
        if FRICTION {
            self.tangential::<B>(c);
            if ROLL {
                self.rolling::<B>(c);
            }
        }
        if !FRICTION {
            for l in 0..LANES {
                self.kt[l] = R::ZERO;
                self.nfx[l] = R::ZERO;
                self.nfy[l] = R::ZERO;
                self.nfz[l] = R::ZERO;
                self.loss[l] = R::ZERO;
                self.mindlin[l] = R::ZERO;
                self.sliding[l] = false;
                self.ai[l] = R::ZERO;
                self.aj[l] = R::ZERO;
            }
        }
        if c.law.damped() {
            self.dashpots::<B, FRICTION>(c);
        }
        // stiffness at the deepest overlap of the next step ([`crate::stability`]: the
        // approach, then the growth factor of k ∝ √δ). `tmp` holds the closing speed, then
        // the approach; the roots are taken in a loop of their own so that they vectorise.
        for l in 0..LANES {
            let a_next = crate::stability::next_step_approach(self.tmp[l], c.dt_next);
            self.tmp[l] = a_next;
            self.dist[l] = R::ONE + a_next / self.delta[l];
        }
        for l in 0..LANES {
            self.dist[l] = self.dist[l].sqrt_exact();
        }
        for l in 0..LANES {
            let grow = crate::stability::stiffness_growth(self.tmp[l], self.delta[l], self.dist[l]);
            // without friction k_t and the lever arms are zero: the weight is k_n/m
            let (rot_i, rot_j) = if FRICTION {
                (self.ai[l] * self.ai[l] * self.iii[l], self.aj[l] * self.aj[l] * self.iij[l])
            } else {
                (R::ZERO, R::ZERO)
            };
            let (kn, kt) = (self.kn[l] * grow, self.kt[l] * grow);
            self.grow[l] = grow;
            // kept for the split below
            self.kn_grown[l] = kn;
            self.kt_grown[l] = kt;
            self.rot_i[l] = rot_i;
            self.rot_j[l] = rot_j;
            self.weight[l] = crate::stability::end_weight(kn, kt, self.imi[l], rot_i);
            self.weight_j[l] = crate::stability::end_weight(kn, kt, self.imj[l], rot_j);
            self.dist[l] = self.weight[l] * self.weight_j[l];
        }
        for l in 0..LANES {
            self.dist[l] = self.dist[l].sqrt_exact();
        }
        for l in 0..LANES {
            let (wi, wj) = crate::stability::contact_weights(
                self.kn_grown[l],
                self.kt_grown[l],
                [self.imi[l], self.imj[l]],
                [self.rot_i[l], self.rot_j[l]],
                [self.weight[l], self.weight_j[l]],
                self.dist[l],
            );
            self.weight[l] = wi;
            self.weight_j[l] = wj;
        }
        if ROLL {
            self.rolling_weights(c);
        }
        if c.law.damped() {
            self.dashpot_weights::<FRICTION>(c);
        }
    }

    /// The dashpots ([`crate::dashpot`]): c_n = η·√(k_n·m*) and c_t = c_n·√(k_t/k_n); the
    /// force c_n·(v·n)·n, and c_t·v_t while the contact sticks, added to the force on i and
    /// (the tangential part) to n × F_t; their work over the step in `dloss`. On entry `tmp`
    /// holds the closing speed −v·n, and with friction `vt*` the tangential velocity.
    #[inline(always)]
    fn dashpots<B: Backend<R>, const FRICTION: bool>(&mut self, c: &PassConsts<R>) {
        for l in 0..LANES {
            self.cn[l] = crate::dashpot::coefficient::<R, B>(c.law.damping, self.kn[l], self.imi[l] + self.imj[l]);
        }
        for l in 0..LANES {
            let c_n = self.cn[l];
            let vn = -self.tmp[l];
            let f = c_n * vn;
            let (nx, ny, nz) = (self.nx[l], self.ny[l], self.nz[l]);
            self.fx[l] += nx * f;
            self.fy[l] += ny * f;
            self.fz[l] += nz * f;
            let mut power = f * vn;
            if FRICTION {
                let c_t = if self.sliding[l] { R::ZERO } else { c_n * c.law.tangential_damping };
                let (vx, vy, vz) = (self.vtx[l], self.vty[l], self.vtz[l]);
                let (dx, dy, dz) = (vx * c_t, vy * c_t, vz * c_t);
                self.fx[l] += dx;
                self.fy[l] += dy;
                self.fz[l] += dz;
                self.nfx[l] += ny * dz - nz * dy;
                self.nfy[l] += nz * dx - nx * dz;
                self.nfz[l] += nx * dy - ny * dx;
                power += dx * vx + dy * vy + dz * vz;
            }
            self.dloss[l] = power * c.dt_hist;
        }
    }

    /// The dashpots' weights in the damping rows of the bound ([`crate::dashpot`]): the same
    /// splits as the stiffnesses' ([`crate::stability::contact_weights`]) with (c_n, c_t), each
    /// grown by [`crate::dashpot::coefficient_growth`] of the stiffness growth.
    #[inline(always)]
    fn dashpot_weights<const FRICTION: bool>(&mut self, c: &PassConsts<R>) {
        for l in 0..LANES {
            let c_n = self.cn[l] * crate::dashpot::coefficient_growth(self.grow[l]);
            let (c_t, rot_i, rot_j) = if FRICTION {
                let (ai, aj) = (self.ai[l], self.aj[l]);
                (c_n * c.law.tangential_damping, ai * ai * self.iii[l], aj * aj * self.iij[l])
            } else {
                (R::ZERO, R::ZERO, R::ZERO)
            };
            self.kn_grown[l] = c_n;
            self.kt_grown[l] = c_t;
            self.rot_i[l] = rot_i;
            self.rot_j[l] = rot_j;
            self.dw[l] = crate::stability::end_weight(c_n, c_t, self.imi[l], rot_i);
            self.dw_j[l] = crate::stability::end_weight(c_n, c_t, self.imj[l], rot_j);
            self.dist[l] = self.dw[l] * self.dw_j[l];
        }
        for l in 0..LANES {
            self.dist[l] = self.dist[l].sqrt_exact();
        }
        for l in 0..LANES {
            let (wi, wj) = crate::stability::contact_weights(
                self.kn_grown[l],
                self.kt_grown[l],
                [self.imi[l], self.imj[l]],
                [self.rot_i[l], self.rot_j[l]],
                [self.dw[l], self.dw_j[l]],
                self.dist[l],
            );
            self.dw[l] = wi;
            self.dw_j[l] = wj;
        }
    }

    /// The rolling spring's share of the weights, added to the contact's: k_r at the grown
    /// k_n acting on the spins alone ([`crate::stability::rolling_weights`]). `kt_grown`,
    /// `rot_i` and `rot_j` serve as scratch (the contact's weights are done with them).
    #[inline(always)]
    fn rolling_weights(&mut self, c: &PassConsts<R>) {
        for l in 0..LANES {
            let k_r = crate::rolling::rolling_stiffness(c.law.rolling_factor, self.rstar[l], self.kn_grown[l]);
            self.kt_grown[l] = k_r;
            self.rot_i[l] = crate::stability::end_weight(k_r, R::ZERO, self.iii[l], R::ZERO);
            self.rot_j[l] = crate::stability::end_weight(k_r, R::ZERO, self.iij[l], R::ZERO);
            self.dist[l] = self.rot_i[l] * self.rot_j[l];
        }
        for l in 0..LANES {
            self.dist[l] = self.dist[l].sqrt_exact();
        }
        for l in 0..LANES {
            let (wi, wj) = crate::stability::rolling_weights(
                self.kt_grown[l],
                [self.iii[l], self.iij[l]],
                [self.rot_i[l], self.rot_j[l]],
                self.dist[l],
            );
            self.weight[l] += wi;
            self.weight_j[l] += wj;
        }
    }

    /// The rolling part ([`crate::rolling::rolling`]): turn the stored torque into the tangent
    /// plane (magnitude kept), add −k_r·Δθ_r, cap at μ_r·R*·F_n; the loss at the cap and the
    /// spring's U·Δk_r/k_r (added to `mindlin`). On entry `tmp` holds the closing speed of the
    /// contact points (as [`Self::tangential`] leaves it), the torques n × F_t are in `nf*`.
    #[inline(always)]
    fn rolling<B: Backend<R>>(&mut self, c: &PassConsts<R>) {
        let four = R::from_f64(4.0);
        let mut px = [R::ZERO; LANES];
        let mut py = [R::ZERO; LANES];
        let mut pz = [R::ZERO; LANES];
        let mut ux = [R::ZERO; LANES];
        let mut uy = [R::ZERO; LANES];
        let mut uz = [R::ZERO; LANES];
        let mut old2 = [R::ZERO; LANES];
        let mut ratio = [R::ZERO; LANES];
        for l in 0..LANES {
            let (nx, ny, nz) = (self.nx[l], self.ny[l], self.nz[l]);
            // Δθ_r = P·(ω_i − ω_j)·Δt̃
            let wx = self.wix[l] - self.wjx[l];
            let wy = self.wiy[l] - self.wjy[l];
            let wz = self.wiz[l] - self.wjz[l];
            let wn = wx * nx + wy * ny + wz * nz;
            ux[l] = (wx - nx * wn) * c.dt_hist;
            uy[l] = (wy - ny * wn) * c.dt_hist;
            uz[l] = (wz - nz * wn) * c.dt_hist;
            let (hx, hy, hz) = (self.rhx[l], self.rhy[l], self.rhz[l]);
            let o2 = hx * hx + hy * hy + hz * hz;
            old2[l] = o2;
            let hn = hx * nx + hy * ny + hz * nz;
            px[l] = hx - nx * hn;
            py[l] = hy - ny * hn;
            pz[l] = hz - nz * hn;
            let p2 = px[l] * px[l] + py[l] * py[l] + pz[l] * pz[l];
            let r = o2 / p2;
            ratio[l] = if o2 > R::ZERO && p2 > R::ZERO { r } else { R::ZERO };
        }
        for l in 0..LANES {
            ratio[l] = B::sqrt(ratio[l]);
        }
        let mut tx = [R::ZERO; LANES];
        let mut ty = [R::ZERO; LANES];
        let mut tz = [R::ZERO; LANES];
        let mut kr = [R::ZERO; LANES];
        let mut t2 = [R::ZERO; LANES];
        for l in 0..LANES {
            let k_r = crate::rolling::rolling_stiffness(c.law.rolling_factor, self.rstar[l], self.kn[l]);
            kr[l] = k_r;
            let s = ratio[l];
            let o = old2[l] > R::ZERO;
            tx[l] = if o { px[l] * s } else { self.rhx[l] } - ux[l] * k_r;
            ty[l] = if o { py[l] * s } else { self.rhy[l] } - uy[l] * k_r;
            tz[l] = if o { pz[l] * s } else { self.rhz[l] } - uz[l] * k_r;
            t2[l] = tx[l] * tx[l] + ty[l] * ty[l] + tz[l] * tz[l];
            // the spring's U·Δk_r/k_r, as the Mindlin term (k_r ∝ k_n ∝ √δ)
            let m = -(old2[l] * -self.tmp[l] * c.dt_hist / (four * k_r * self.delta[l]));
            self.mindlin[l] += if old2[l] > R::ZERO && k_r > R::ZERO { m } else { R::ZERO };
        }
        let mut mag = [R::ZERO; LANES];
        for l in 0..LANES {
            mag[l] = B::sqrt(t2[l]);
        }
        for l in 0..LANES {
            let k_r = kr[l];
            let f_n = self.kn[l] * self.delta[l] * R::from_f64(2.0 / 3.0);
            let cap = c.law.rolling_friction * self.rstar[l] * f_n;
            let capped = t2[l] > cap * cap;
            let m = mag[l];
            let scale = if m > R::ZERO { cap / m } else { R::ZERO };
            let loss = if k_r > R::ZERO { cap * (m - cap).max(R::ZERO) / k_r } else { R::ZERO };
            let s = if capped { scale } else { R::ONE };
            self.rloss[l] = if capped { loss } else { R::ZERO };
            self.rhx[l] = tx[l] * s;
            self.rhy[l] = ty[l] * s;
            self.rhz[l] = tz[l] * s;
        }
    }

    /// The tangential part: rotate the stored force into the tangent plane (magnitude kept),
    /// add k_t·Δu_t, cap at μ·F_n; torques, friction loss and the Mindlin term. On entry
    /// `tmp` holds the closing speed of the centres; on exit, that of the contact points.
    #[inline(always)]
    fn tangential<B: Backend<R>>(&mut self, c: &PassConsts<R>) {
        let four = R::from_f64(4.0);
        // scratch use: `dist` for |F_old|²/|proj|², then |trial|²
        let mut px = [R::ZERO; LANES];
        let mut py = [R::ZERO; LANES];
        let mut pz = [R::ZERO; LANES];
        let mut ux = [R::ZERO; LANES];
        let mut uy = [R::ZERO; LANES];
        let mut uz = [R::ZERO; LANES];
        let mut old2 = [R::ZERO; LANES];
        for l in 0..LANES {
            let (nx, ny, nz) = (self.nx[l], self.ny[l], self.nz[l]);
            let half_delta = self.delta[l] * R::HALF;
            let (ai, aj) = (self.ri[l] - half_delta, self.rj[l] - half_delta);
            self.ai[l] = ai;
            self.aj[l] = aj;
            // relative velocity of the contact points: v − (ω_i a_i + ω_j a_j) × n
            let sx = self.wix[l] * ai + self.wjx[l] * aj;
            let sy = self.wiy[l] * ai + self.wjy[l] * aj;
            let sz = self.wiz[l] * ai + self.wjz[l] * aj;
            let vx = self.vx[l] - (sy * nz - sz * ny);
            let vy = self.vy[l] - (sz * nx - sx * nz);
            let vz = self.vz[l] - (sx * ny - sy * nx);
            let vn = vx * nx + vy * ny + vz * nz;
            self.tmp[l] = -vn;
            self.vtx[l] = vx - nx * vn;
            self.vty[l] = vy - ny * vn;
            self.vtz[l] = vz - nz * vn;
            ux[l] = self.vtx[l] * c.dt_hist;
            uy[l] = self.vty[l] * c.dt_hist;
            uz[l] = self.vtz[l] * c.dt_hist;
            let (hx, hy, hz) = (self.hx[l], self.hy[l], self.hz[l]);
            let o2 = hx * hx + hy * hy + hz * hz;
            old2[l] = o2;
            let hn = hx * nx + hy * ny + hz * nz;
            px[l] = hx - nx * hn;
            py[l] = hy - ny * hn;
            pz[l] = hz - nz * hn;
            let p2 = px[l] * px[l] + py[l] * py[l] + pz[l] * pz[l];
            let ratio = o2 / p2;
            self.dist[l] = if o2 > R::ZERO && p2 > R::ZERO { ratio } else { R::ZERO };
        }
        for l in 0..LANES {
            self.dist[l] = B::sqrt(self.dist[l]);
        }
        let mut tx = [R::ZERO; LANES];
        let mut ty = [R::ZERO; LANES];
        let mut tz = [R::ZERO; LANES];
        for l in 0..LANES {
            let k_t = c.law.k_t(self.sr[l]);
            self.kt[l] = k_t;
            // rotated old force (zero when there was none, or when it was along n)
            let s = self.dist[l];
            let o = old2[l] > R::ZERO;
            tx[l] = if o { px[l] * s } else { self.hx[l] } + ux[l] * k_t;
            ty[l] = if o { py[l] * s } else { self.hy[l] } + uy[l] * k_t;
            tz[l] = if o { pz[l] * s } else { self.hz[l] } + uz[l] * k_t;
            self.dist[l] = tx[l] * tx[l] + ty[l] * ty[l] + tz[l] * tz[l];
            // incremental Mindlin: F·du = dU + U·dk_t/k_t with U = |F|²/(2k_t) and
            // dk_t/k_t = dδ/(2δ); book U·dk_t/k_t so that the balance closes
            let m = -(old2[l] * -self.tmp[l] * c.dt_hist / (four * k_t * self.delta[l]));
            self.mindlin[l] = if old2[l] > R::ZERO && k_t > R::ZERO { m } else { R::ZERO };
        }
        let mut mag = [R::ZERO; LANES];
        for l in 0..LANES {
            mag[l] = B::sqrt(self.dist[l]);
        }
        for l in 0..LANES {
            let k_t = self.kt[l];
            let f_n = self.kn[l] * self.delta[l] * R::from_f64(2.0 / 3.0);
            let cap = c.law.friction * f_n;
            let slide = self.dist[l] > cap * cap;
            let m = mag[l];
            let scale = if m > R::ZERO { cap / m } else { R::ZERO };
            let loss = if k_t > R::ZERO { cap * (m - cap).max(R::ZERO) / k_t } else { R::ZERO };
            let s = if slide { scale } else { R::ONE };
            let (ftx, fty, ftz) = (tx[l] * s, ty[l] * s, tz[l] * s);
            self.sliding[l] = slide;
            self.loss[l] = if slide { loss } else { R::ZERO };
            self.hx[l] = ftx;
            self.hy[l] = fty;
            self.hz[l] = ftz;
            self.fx[l] += ftx;
            self.fy[l] += fty;
            self.fz[l] += ftz;
            let (nx, ny, nz) = (self.nx[l], self.ny[l], self.nz[l]);
            self.nfx[l] = ny * ftz - nz * fty;
            self.nfy[l] = nz * ftx - nx * ftz;
            self.nfz[l] = nx * fty - ny * ftx;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hertz_mindlin::{normal, tangential, ContactLaw};
    use crate::{Libm, Material, Vec3};

    /// A deterministic generator of values in [lo, hi).
    struct Gen(u64);
    impl Gen {
        fn next(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    #[test]
    fn lanes_match_the_scalar_law_bit_for_bit() {
        lanes_match(false, 1.0);
    }

    #[test]
    fn lanes_match_the_scalar_law_bit_for_bit_with_rolling_resistance() {
        lanes_match(true, 1.0);
    }

    #[test]
    fn lanes_match_the_scalar_law_bit_for_bit_with_dashpots() {
        lanes_match(false, 0.3);
        lanes_match(true, 0.6);
    }

    fn lanes_match(roll: bool, restitution: f64) {
        // The scalar functions of `hertz_mindlin` (and `rolling`) are the specification; the
        // lanes evaluate the same operations in the same order, so every result must have the
        // same bits. Cases: overlaps from 1e-6 to 0.5 R, stick and slip (rolling and at the
        // rolling cap), no history, history along n, coincident centres.
        let mu_r = if roll { 0.1 } else { 0.0 };
        let law: ContactLaw<f64> =
            ContactLaw::new(&Material { rolling_friction: mu_r, restitution, ..Material::default() });
        let c = PassConsts { law, dt_hist: 0.1, dt_next: 0.1 };
        let mut g = Gen(7);
        let mut b = Batch::<f64>::new();
        let mut cases = 0;
        for round in 0..40 {
            for l in 0..LANES {
                let (ri, rj) = (g.next(0.4, 0.8), g.next(0.4, 0.8));
                let dir = Vec3::new(g.next(-1.0, 1.0), g.next(-1.0, 1.0), g.next(-1.0, 1.0));
                let dir = dir * (1.0 / dir.norm2().sqrt());
                let overlap = (ri + rj) * libm::pow(10.0, g.next(-6.0, -0.3));
                let d = if round == 0 && l == 0 { Vec3::ZERO } else { dir * (ri + rj - overlap) };
                b.dx[l] = d.x;
                b.dy[l] = d.y;
                b.dz[l] = d.z;
                b.d2[l] = d.norm2();
                b.ri[l] = ri;
                b.rj[l] = rj;
                b.vx[l] = g.next(-0.01, 0.01);
                b.vy[l] = g.next(-0.01, 0.01);
                b.vz[l] = g.next(-0.01, 0.01);
                for w in [&mut b.wix, &mut b.wiy, &mut b.wiz, &mut b.wjx, &mut b.wjy, &mut b.wjz] {
                    w[l] = g.next(-0.02, 0.02);
                }
                b.imi[l] = 1.0 / crate::sphere_mass(ri);
                b.imj[l] = 1.0 / crate::sphere_mass(rj);
                b.iii[l] = 1.0 / crate::sphere_inertia(ri);
                b.iij[l] = 1.0 / crate::sphere_inertia(rj);
                // history: none, large (slides), small, or along the normal
                let scale = [0.0, 1.0, 1e-4, 1e-2][l % 4];
                let h = if l % 8 == 7 {
                    dir * 1e-3
                } else {
                    Vec3::new(g.next(-1.0, 1.0), g.next(-1.0, 1.0), g.next(-1.0, 1.0)) * scale
                };
                b.hx[l] = h.x;
                b.hy[l] = h.y;
                b.hz[l] = h.z;
                // rolling torque: none, large (at the cap), small, or along the normal
                let m = if l % 8 == 3 {
                    dir * 1e-5
                } else {
                    Vec3::new(g.next(-1.0, 1.0), g.next(-1.0, 1.0), g.next(-1.0, 1.0)) * [1e-2, 0.0, 1e-7, 1e-4][l % 4]
                };
                b.rhx[l] = m.x;
                b.rhy[l] = m.y;
                b.rhz[l] = m.z;
            }
            let input = b.clone();
            if roll {
                b.evaluate::<Libm, true, true>(&c);
            } else {
                b.evaluate::<Libm, true, false>(&c);
            }
            for l in 0..LANES {
                let d = Vec3::new(input.dx[l], input.dy[l], input.dz[l]);
                let nc = normal::<f64, Libm>(&law, d, input.d2[l], input.ri[l], input.rj[l]).expect("touching");
                assert!(b.valid[l]);
                let half = nc.delta * 0.5;
                let (ai, aj) = (input.ri[l] - half, input.rj[l] - half);
                let wi = Vec3::new(input.wix[l], input.wiy[l], input.wiz[l]);
                let wj = Vec3::new(input.wjx[l], input.wjy[l], input.wjz[l]);
                let v = Vec3::new(input.vx[l], input.vy[l], input.vz[l]) - (wi * ai + wj * aj).cross(nc.n);
                let vn = v.dot(nc.n);
                let du = (v - nc.n * vn) * c.dt_hist;
                let old = Vec3::new(input.hx[l], input.hy[l], input.hz[l]);
                let t = tangential::<f64, Libm>(&law, &nc, old, du);
                let mut f = nc.n * (-nc.f_n) + t.f_t;
                let mut nxf = nc.n.cross(t.f_t);
                if law.damped() {
                    // the dashpots (dashpot.rs): c_n·(v·n)·n, and c_t·v_t unless sliding
                    let c_n =
                        crate::dashpot::coefficient::<f64, Libm>(law.damping, nc.k_n, input.imi[l] + input.imj[l]);
                    let c_t = if t.sliding { 0.0 } else { c_n * law.tangential_damping };
                    let vt = v - nc.n * vn;
                    let (fd, td) = (nc.n * (c_n * vn), vt * c_t);
                    f = f + fd + td;
                    nxf += nc.n.cross(td);
                    let power = c_n * vn * vn + td.dot(vt);
                    assert_eq!(b.dloss[l].to_bits(), (power * c.dt_hist).to_bits(), "dashpot work, lane {l}");
                    assert!(c_n > 0.0 && b.dw[l] > 0.0 && b.dw_j[l] > 0.0, "dashpot weights, lane {l}");
                }
                let bits = |x: f64| x.to_bits();
                assert_eq!([b.fx[l], b.fy[l], b.fz[l]].map(bits), f.to_array().map(bits), "force, lane {l}");
                assert_eq!([b.hx[l], b.hy[l], b.hz[l]].map(bits), t.f_t.to_array().map(bits), "history, lane {l}");
                assert_eq!((bits(b.kn[l]), bits(b.kt[l])), (bits(nc.k_n), bits(t.k_t)));
                assert_eq!(b.sliding[l], t.sliding);
                assert_eq!(bits(b.loss[l]), bits(t.friction_loss));
                assert_eq!([b.nfx[l], b.nfy[l], b.nfz[l]].map(bits), nxf.to_array().map(bits));
                // the weight: the stiffness after closing for the next step, as the module says
                let a = 2.0 * (-vn).max(0.0) * c.dt_next;
                let grow = if a == 0.0 {
                    1.0
                } else if a * 50.0 <= nc.delta {
                    1.0 + a * 0.5 / nc.delta
                } else {
                    (1.0 + a / nc.delta).sqrt()
                };
                let (kn, kt) = (nc.k_n * grow, t.k_t * grow);
                let rot = [ai * ai * input.iii[l], aj * aj * input.iij[l]];
                let g = [
                    crate::stability::end_weight(kn, kt, input.imi[l], rot[0]),
                    crate::stability::end_weight(kn, kt, input.imj[l], rot[1]),
                ];
                let (mut wi, mut wj) = crate::stability::contact_weights(
                    kn,
                    kt,
                    [input.imi[l], input.imj[l]],
                    rot,
                    g,
                    (g[0] * g[1]).sqrt(),
                );
                if roll {
                    // the rolling law and its share of the weights
                    let r_star = input.ri[l] * input.rj[l] / (input.ri[l] + input.rj[l]);
                    let w = Vec3::new(input.wix[l], input.wiy[l], input.wiz[l])
                        - Vec3::new(input.wjx[l], input.wjy[l], input.wjz[l]);
                    let dtheta = (w - nc.n * w.dot(nc.n)) * c.dt_hist;
                    let old = Vec3::new(input.rhx[l], input.rhy[l], input.rhz[l]);
                    let r = crate::rolling::rolling::<f64, Libm>(&law, &nc, r_star, old, dtheta);
                    assert_eq!(
                        [b.rhx[l], b.rhy[l], b.rhz[l]].map(bits),
                        r.m_r.to_array().map(bits),
                        "torque, lane {l}"
                    );
                    assert_eq!(bits(b.rloss[l]), bits(r.loss), "rolling loss, lane {l}");
                    let k_r = crate::rolling::rolling_stiffness(law.rolling_factor, r_star, kn);
                    let inv_i = [input.iii[l], input.iij[l]];
                    let gr = [k_r * inv_i[0], k_r * inv_i[1]];
                    let (ri, rj) = crate::stability::rolling_weights(k_r, inv_i, gr, (gr[0] * gr[1]).sqrt());
                    wi += ri;
                    wj += rj;
                    if r.capped {
                        cases += 1_000_000;
                    }
                }
                assert_eq!((bits(b.weight[l]), bits(b.weight_j[l])), (bits(wi), bits(wj)), "weights, lane {l}");
                cases += 1;
                if t.sliding {
                    cases += 1000;
                }
            }
        }
        // both regimes were exercised (and, with rolling resistance, the cap)
        assert!(cases % 1000 > 100 && (cases / 1000) % 1000 > 20, "{cases}");
        assert!(!roll || cases / 1_000_000 > 20, "{cases}");
    }
}
