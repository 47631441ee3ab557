//! Measures of the current state ([`World::measure`]): what needs a pass over the contacts
//! (full stress tensor, elastic energy, Σ|f_c|, largest overlap) and the kinetic energy
//! synchronised with the force.

use crate::hertz_mindlin::{elastic_energy, normal, Normal};
use crate::metric::Metric;
use crate::neighbors::PositionView;
use crate::particles::{LAST, NC, T};
use crate::{Backend, ContactForce, Measures, Real, Synchronise, Vec3};

use super::kinematics::Current;
use super::World;

/// Sums over the contacts for [`World::measure`].
#[derive(Debug, Clone, Copy)]
struct ContactSums {
    stress: [[f64; 3]; 3],
    elastic: f64,
    sum_fc: f64,
    max_overlap: f64,
}

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> World<R, N, P, B, PR> {
    /// Kinetic energy at the integer step, from the velocities synchronised with the force
    /// ([`Synchronise`]).
    fn kinetic_now(&self) -> f64 {
        let p = &self.p;
        let local = self.params.local_damping;
        let s = Synchronise::new(self.dt_prev, self.alpha, local);
        let sw = Synchronise::new(self.dt_prev, self.alpha_spin(), local);
        let mut ke = 0.0f64;
        for i in 0..p.n {
            let r = p.sr[i][LAST].to_f64();
            let m = crate::sphere_mass(r);
            let inertia = crate::sphere_inertia(r);
            let sync = |v: R, f: R, inv: R| s.velocity(v.to_f64(), f.to_f64(), inv.to_f64());
            let syncw = |v: R, f: R, inv: R| sw.velocity(v.to_f64(), f.to_f64(), inv.to_f64());
            let u = [
                sync(p.um[i][0], p.ft[i][0], p.um[i][LAST]),
                sync(p.um[i][1], p.ft[i][1], p.um[i][LAST]),
                sync(p.um[i][2], p.ft[i][2], p.um[i][LAST]),
            ];
            let u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
            let w2 = if self.frictional {
                let w = [
                    syncw(p.wi[i][0], p.ft[i][T], p.wi[i][LAST]),
                    syncw(p.wi[i][1], p.ft[i][T + 1], p.wi[i][LAST]),
                    syncw(p.wi[i][2], p.ft[i][T + 2], p.wi[i][LAST]),
                ];
                w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
            } else {
                let w = [p.wi[i][0].to_f64(), p.wi[i][1].to_f64(), p.wi[i][2].to_f64()];
                w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
            };
            ke += 0.5 * m * u2 + 0.5 * inertia * w2;
        }
        ke
    }

    /// The measures that need a pass over the contacts, computed on demand (read-only, from
    /// the positions and the stored tangential forces, which are exactly those the last force
    /// evaluation applied): the full stress tensor, the elastic energy, Σ|f_c| and the
    /// largest overlap.
    fn contact_sums(&self) -> ContactSums {
        let p = &self.p;
        let law = self.law;
        let mut st = [[0.0f64; 3]; 3];
        let (mut elastic, mut sum_fc, mut max_overlap) = (0.0f64, 0.0f64, 0.0f64);
        self.visit_contacts(|i, j, d, c, ft, mr| {
            let f = c.n * (-c.f_n) + ft;
            let (fa, da) = (f.to_array().map(Real::to_f64), d.to_array().map(Real::to_f64));
            for k in 0..3 {
                for l in 0..3 {
                    st[k][l] -= fa[k] * da[l];
                }
            }
            let [normal_part, tangential_part] = elastic_energy(&law, c, ft);
            elastic += normal_part;
            elastic += tangential_part;
            if self.rolls() {
                let (ri, rj) = (p.sr[i][LAST], p.sr[j][LAST]);
                elastic += crate::rolling::rolling_energy(&law, c, ri * rj / (ri + rj), mr);
            }
            sum_fc += crate::math::sqrt64(f.norm2().to_f64());
            max_overlap = max_overlap.max(c.delta.to_f64() / p.sr[i][LAST].min(p.sr[j][LAST]).to_f64());
        });
        let inv_v = 1.0 / self.cell.volume();
        ContactSums { stress: st.map(|r| r.map(|x| x * inv_v)), elastic, sum_fc, max_overlap }
    }

    /// Every touching pair in list order, with its branch vector d (minimum image, from i to
    /// j), its normal part, its stored tangential force (the force on i; zero without
    /// friction) and rolling torque (on i; zero without rolling resistance): exactly what the
    /// last force evaluation applied.
    fn visit_contacts(&self, g: impl FnMut(usize, usize, Vec3<R>, &Normal<R>, Vec3<R>, Vec3<R>)) {
        if crate::mat3::is_diagonal(&self.cell.h) {
            self.visit_contacts_in::<false>(g);
        } else {
            self.visit_contacts_in::<true>(g);
        }
    }

    fn visit_contacts_in<const G: bool>(&self, mut g: impl FnMut(usize, usize, Vec3<R>, &Normal<R>, Vec3<R>, Vec3<R>)) {
        let p = &self.p;
        let h = Metric::<R, G>::new(&self.cell.h);
        let law = self.law;
        for i in 0..p.n {
            let (a, b) = self.nb.row(i);
            for q in a..b {
                let j = self.nb.j[q] as usize;
                let d = h.branch(Current(p).s(i), Current(p).s(j));
                let Some(c) = normal::<R, B>(&law, d, d.norm2(), p.sr[i][LAST], p.sr[j][LAST]) else { continue };
                let ft =
                    if self.frictional { Vec3::new(self.nb.hx[q], self.nb.hy[q], self.nb.hz[q]) } else { Vec3::ZERO };
                let [mx, my, mz] = self.nb.roll(q);
                g(i, j, d, &c, ft, Vec3::new(mx, my, mz));
            }
        }
    }

    /// Calls `f(i, j)` for every pair of the neighbour list (centres within R_i + R_j + skin at
    /// the last rebuild, or still carrying a tangential history), in list order: each pair
    /// once, in the row of i, the particle of lower rank (size class ⌊log₂ R⌋, then index; see
    /// the crate's neighbour search). Nothing is allocated.
    pub fn for_each_listed_pair(&self, mut f: impl FnMut(usize, usize)) {
        for i in 0..self.p.n {
            let (a, b) = self.nb.row(i);
            for q in a..b {
                f(i, self.nb.j[q] as usize);
            }
        }
    }

    /// Calls `f` for every contact of the last force evaluation, in list order (for output:
    /// force chains, per-contact data). Nothing is allocated.
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactForce)) {
        let mu = self.law.friction.to_f64();
        self.visit_contacts(|i, j, d, c, ft, mr| {
            let f_n = c.f_n.to_f64();
            let t = ft.to_array().map(Real::to_f64);
            let n = c.n.to_array().map(Real::to_f64);
            let t2 = t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
            let cap = mu * f_n;
            f(ContactForce {
                i,
                j,
                branch: d.to_array().map(Real::to_f64),
                normal_force: f_n,
                tangential_force: t,
                force: [t[0] - f_n * n[0], t[1] - f_n * n[1], t[2] - f_n * n[2]],
                sliding: mu > 0.0 && t2 >= cap * cap * (1.0 - 1e-9),
                rolling_torque: mr.to_array().map(Real::to_f64),
            });
        });
    }
    /// The homogenised contact stiffness of the contacts of the last force evaluation (6×6,
    /// Voigt order xx, yy, zz, yz, xz, xy, engineering shear strains; units of E):
    /// [`crate::stiffness`], each contact with k_n = 2·E*·√(R*·δ) and k_t = 8·G*·√(R*·δ) (0 in a
    /// frictionless packing), divided by the cell's volume. Nothing is allocated.
    pub fn contact_stiffness(&self) -> [[f64; 6]; 6] {
        let mut c = [[0.0; 6]; 6];
        let (law, frictional) = (self.law, self.frictional);
        self.visit_contacts(|_, _, d, n, _, _| {
            let k_t = if frictional { law.k_t(n.sr).to_f64() } else { 0.0 };
            crate::stiffness::add_contact(&mut c, d.to_array().map(Real::to_f64), n.k_n.to_f64(), k_t);
        });
        let v = self.cell.volume();
        c.map(|row| row.map(|x| x / v))
    }

    /// Every measure of the current state.
    pub fn measure(&self) -> Measures {
        let p = &self.p;
        let n = p.n;
        let (mut n0, mut n1, mut with) = (0usize, 0usize, 0usize);
        let mut sum_f = 0.0f64;
        for i in 0..n {
            let nc = p.ft[i][NC].to_f64();
            if nc == 0.0 {
                n0 += 1;
            } else if nc == 1.0 {
                n1 += 1;
            }
            if nc > 0.0 {
                with += 1;
                let f2 = (p.ft[i][0] * p.ft[i][0] + p.ft[i][1] * p.ft[i][1] + p.ft[i][2] * p.ft[i][2]).to_f64();
                sum_f += crate::math::sqrt64(f2);
            }
        }
        let c = self.stats.contacts;
        let sums = self.contact_sums();
        let ufr =
            if c > 0 && with > 0 && sums.sum_fc > 0.0 { (sum_f / with as f64) / (sums.sum_fc / c as f64) } else { 0.0 };
        let (pp, q, qp) = crate::invariants(&sums.stress);
        let (principal, major_direction) = crate::mat3::symmetric_eigen(&symmetric(&sums.stress));
        let strain = self.cell.strain();
        Measures {
            step: self.step,
            time: self.time,
            stress: sums.stress,
            principal,
            major_direction,
            p: pp,
            q,
            q_over_p: qp,
            strain,
            eps_a: strain[2],
            eps_v: self.cell.volumetric_strain(),
            ufr,
            z: if n > 0 { 2.0 * c as f64 / n as f64 } else { 0.0 },
            z_mech: crate::mechanical_coordination(c, n, n0, n1),
            contacts: c,
            sliding: self.stats.sliding,
            solid_fraction: self.vol_particles / self.cell.volume(),
            cell: self.cell.sides(),
            cell_matrix: self.cell.h,
            shear_strain: self.cell.shear_strain(),
            deformation_gradient: self.cell.f,
            flips: self.cell.flips,
            rates: self.flow.rates,
            shear_rates: self.flow.shear,
            kinetic: self.kinetic_now(),
            elastic: sums.elastic,
            boundary_work: self.boundary_work,
            damping_loss: self.damping_loss,
            friction_loss: self.friction_loss,
            mindlin_loss: self.mindlin_loss,
            rolling_loss: self.rolling_loss,
            dt: self.dt,
            dt_crit_paper: self.dt_crit_paper(),
            dt_crit_rigorous: self.dt_crit_rigorous(),
            pairs: self.nb.len,
            max_overlap: sums.max_overlap,
        }
    }

    /// The affine stiffness M_k the servo uses (units of E), from the last force evaluation.
    pub fn affine_modulus(&self) -> [f64; 3] {
        self.stats.modulus
    }
}

/// (σ + σᵀ)/2
fn symmetric(s: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = *s;
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] = 0.5 * (s[r][c] + s[c][r]);
        }
    }
    m
}
