//! [`World`]: particles, contacts and the periodic cell in fixed memory, stepped at Δt̃.
//!
//! One step (see [`World::step_with`]):
//! 1. refuse the step if Δt̃ violates the stability policy at the current contacts;
//! 2. compute the axis rates (strain rate or servo) and the new cell;
//! 3. dry run: compute every particle's new velocity, spin and position without storing them,
//!    and refuse the step on a non-finite value or a particle moving more than R̃_min;
//! 4. if the neighbour list must be rebuilt, bin and count it on those new positions, and
//!    refuse the step if it would not fit;
//! 5. commit the kinematics and the cell, rebuild the list, evaluate the contact forces,
//!    the stress, the servo stiffness, the rigorous bound and the energy terms (the touching
//!    pairs in batches of [`crate::batch`] lanes, their results added in list order).
//!
//! Every refusal leaves the state exactly as it was.

//!
//! The type is split by phase: this file holds the struct, its construction and accessors;
//! [`step`] the step, [`dispatch`] the instruction-set dispatch, [`kinematics`] the advance,
//! dry run and commit, [`forces`] the force pass, [`measures`] the measures, [`state`] the
//! checkpoint words and the checksum.

mod dispatch;
mod forces;
#[cfg(test)]
mod general_tests;
mod kinematics;
mod measures;
mod state;
mod step;
#[cfg(test)]
mod tests;

use core::marker::PhantomData;
use core::mem::MaybeUninit;

use crate::control::ServoAxis;
use crate::hertz_mindlin::ContactLaw;
use crate::isa::Isa;
use crate::mat3::{self, Mat3};
use crate::neighbors::Neighbours;
use crate::particles::{Particles, LAST, NC, T};
use crate::{
    dt_crit_paper_tilde, stability, AddError, AxisControl, Backend, CapacityError, Cell, CellControl, ConfigError,
    Damping, Flow, Libm, Params, Particle, Real, StabilityPolicy, StepError, TimeStep, Vec3, ADAPTIVE_GROWTH,
    ADAPTIVE_MAX_OVER_PAPER, MAX_STRAIN_PER_STEP,
};

/// The largest speed a particle may be given (L0/T0, per component, and spin × radius):
/// 10⁶ times the elastic wave speed √(E/ρ) = 1. Beyond it energies overflow; no granular
/// scene comes within orders of magnitude of it.
pub const MAX_SPEED: f64 = 1e6;

/// First word of every checkpoint ("dimdem" + format version 10: the cell as a matrix with its
/// deformation gradient and flips, the shear and spin controls, whether the spins are damped,
/// the rolling friction, its loss and the pairs' rolling histories, the local damping, the
/// restitution).
pub const CHECKPOINT_MAGIC: u64 = 0x6469_6d64_656d_000a;

/// What the last force evaluation found.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Stats {
    /// σ̃_kk (the full tensor and the other measures are computed on demand by `measure`)
    diag: [f64; 3],
    /// σ̃_yz, σ̃_xz, σ̃_xy, symmetrised (evaluated on a general cell only)
    shear: [f64; 3],
    /// affine stiffness M_k (evaluated only while an axis is stress-controlled)
    modulus: [f64; 3],
    /// affine shear stiffnesses M_ij (evaluated only while a shear component is)
    shear_modulus: [f64; 3],
    omega_b: f64,
    contacts: usize,
    sliding: usize,
}

/// A [`World`] with room for the rolling-resistance history of all its `P` pairs, for a
/// material with `rolling_friction` > 0, without spelling out the backend:
/// `RollingWorld<f64, 1000, 8000>` is `World<f64, 1000, 8000, Libm, 8000>` (the same type, the
/// same bits); its memory is `P·3·size_of::<R>()` bytes more than the world without it.
pub type RollingWorld<R, const N: usize, const P: usize, B = Libm> = World<R, N, P, B, P>;

/// A DEM world of at most `N` spheres and `P` neighbour pairs, in precision `R` with square
/// roots from backend `B`, with room for the rolling-resistance history of `PR` pairs: 0 (the
/// default: no rolling resistance, nothing stored for it) or `P` (a material with
/// `rolling_friction` > 0 needs it; see [`crate::rolling`]).
///
/// Memory is fixed by the capacities: `size_of::<World<R, N, P>>()` is about
/// `N·(20·size_of::<R>() + 24) + P·(4 + 3·size_of::<R>())` bytes, plus `PR·3·size_of::<R>()`
/// (the `BYTES` constant is exact). `P` must hold the neighbour pairs of the densest state the
/// scene reaches (about 4–6 per particle for a dense packing with the default skin).
#[derive(Debug, Clone)]
pub struct World<R: Real, const N: usize, const P: usize, B: Backend<R> = Libm, const PR: usize = 0> {
    p: Particles<R, N>,
    nb: Neighbours<R, N, P, PR>,
    cell: Cell,
    /// the cell at the last rebuild
    h_ref: Mat3,
    params: Params,
    law: ContactLaw<R>,
    /// Δt̃ of the next step: `params.time_step` resolved at the current R̃_min (∞ for a
    /// fraction of the paper's step before any particle), or the adaptive schedule's
    dt: f64,
    /// Δt̃ of the last step taken (= `dt` with a fixed step)
    dt_prev: f64,
    alpha: f64,
    frictional: bool,
    /// μ_r > 0 (then `PR` = `P`): rolling torques are computed and their history kept
    rolling: bool,
    control: CellControl,
    /// the servo memories of the axes and of the shear components
    servo: [ServoAxis; 6],
    /// the loading of the last step
    flow: Flow,
    stats: Stats,
    boundary_work: f64,
    damping_loss: f64,
    friction_loss: f64,
    mindlin_loss: f64,
    rolling_loss: f64,
    step: u64,
    time: f64,
    r_min: f64,
    r_max: f64,
    vol_particles: f64,
    ready: bool,
    /// the copy of the step that runs ([`Isa::Avx2`], [`Isa::Avx512`] only where available)
    isa: Isa,
    poisoned: Option<StepError>,
    margin_band: u8,
    heuristic_unsafe: bool,
    converged: [bool; 6],
    _backend: PhantomData<B>,
}

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> World<R, N, P, B, PR> {
    /// The exact static footprint of this world type in bytes.
    pub const BYTES: usize = core::mem::size_of::<Self>();
    /// Bytes per particle of the particle arrays and the grid, without the pair list.
    pub const BYTES_PER_PARTICLE_BASE: usize = 21 * R::BYTES + 8 + 4 * 4;
    /// Bytes per neighbour pair (index and tangential history, and the rolling history when
    /// `PR` = `P`).
    pub const BYTES_PER_PAIR: usize = 4 + 3 * R::BYTES + if PR > 0 { 3 * R::BYTES } else { 0 };

    /// An empty world with `params` in a periodic cell of sides `cell` (L0). The world is
    /// returned by value, so it passes through the stack: for large capacities build it in
    /// place with [`Self::new_in_place`] (the host does, in a `Box`).
    pub fn new(params: Params, cell: [f64; 3]) -> Result<Self, ConfigError> {
        let mut slot = MaybeUninit::<Self>::uninit();
        Self::new_in_place(&mut slot, params, cell)?;
        // SAFETY: `new_in_place` returned `Ok`, which it does only after initialising every
        // field of `slot` (see its proof).
        #[allow(unsafe_code)]
        Ok(unsafe { slot.assume_init() })
    }

    /// Builds an empty world directly in `slot` (for instance the memory of a
    /// `Box::<World<..>>::new_uninit()`), writing the arrays element by element so that no
    /// world-sized value is ever on the stack. On `Ok`, `slot` is fully initialised and the
    /// returned reference is the world; on `Err` (invalid `params` or `cell`), nothing was
    /// written.
    pub fn new_in_place(
        slot: &mut MaybeUninit<Self>,
        params: Params,
        cell: [f64; 3],
    ) -> Result<&mut Self, ConfigError> {
        Self::new_in_place_with_cell(slot, params, Cell::new(cell)?)
    }

    /// [`Self::new_in_place`] with any cell ([`Cell::from_matrix`]: a sheared one, say), whose
    /// current matrix becomes the strain reference.
    pub fn new_in_place_with_cell(
        slot: &mut MaybeUninit<Self>,
        params: Params,
        cell: Cell,
    ) -> Result<&mut Self, ConfigError> {
        const {
            assert!(N >= 1, "capacity N must be at least 1");
            assert!(N < u32::MAX as usize && P < u32::MAX as usize, "capacities must fit in u32");
            assert!(PR == 0 || PR == P, "the rolling-history capacity PR must be 0 or P");
        }
        params.validate()?;
        Self::rolling_capacity(&params)?;
        let cell = Cell::from_matrix(cell.h)?;
        let w = slot.as_mut_ptr();
        // SAFETY: `w` points to memory valid for writes and aligned for `Self` (it comes from
        // a `&mut MaybeUninit<Self>`). Each field is written once through `addr_of_mut!`,
        // which neither reads nor makes a reference to uninitialised memory; `p` and `nb` are
        // written by their own `init_in_place`, whose contracts are met by the same argument.
        // `every_field_is_written_by_new_in_place` below lists every field exhaustively, so
        // adding a field without writing it here fails to compile. After the writes every
        // field is initialised, so the `&mut Self` made from `slot` is valid.
        #[allow(unsafe_code)]
        unsafe {
            use core::ptr::addr_of_mut;
            Particles::init_in_place(addr_of_mut!((*w).p));
            Neighbours::init_in_place(addr_of_mut!((*w).nb));
            addr_of_mut!((*w).h_ref).write(cell.h);
            addr_of_mut!((*w).cell).write(cell);
            addr_of_mut!((*w).law).write(ContactLaw::new(&params.material));
            addr_of_mut!((*w).frictional).write(params.material.is_frictional());
            addr_of_mut!((*w).rolling).write(params.material.has_rolling_resistance());
            addr_of_mut!((*w).params).write(params);
            addr_of_mut!((*w).dt).write(params.time_step.resolve(f64::INFINITY));
            addr_of_mut!((*w).dt_prev).write(params.time_step.resolve(f64::INFINITY));
            addr_of_mut!((*w).alpha).write(0.0);
            addr_of_mut!((*w).control).write(CellControl::fixed());
            addr_of_mut!((*w).servo).write([ServoAxis::default(); 6]);
            addr_of_mut!((*w).flow).write(Flow::default());
            addr_of_mut!((*w).stats).write(Stats::default());
            addr_of_mut!((*w).boundary_work).write(0.0);
            addr_of_mut!((*w).damping_loss).write(0.0);
            addr_of_mut!((*w).friction_loss).write(0.0);
            addr_of_mut!((*w).mindlin_loss).write(0.0);
            addr_of_mut!((*w).rolling_loss).write(0.0);
            addr_of_mut!((*w).step).write(0);
            addr_of_mut!((*w).time).write(0.0);
            addr_of_mut!((*w).r_min).write(f64::INFINITY);
            addr_of_mut!((*w).r_max).write(0.0);
            addr_of_mut!((*w).vol_particles).write(0.0);
            addr_of_mut!((*w).ready).write(false);
            addr_of_mut!((*w).isa).write(Isa::best());
            addr_of_mut!((*w).poisoned).write(None);
            addr_of_mut!((*w).margin_band).write(0);
            addr_of_mut!((*w).heuristic_unsafe).write(false);
            addr_of_mut!((*w).converged).write([false; 6]);
            addr_of_mut!((*w)._backend).write(PhantomData);
            Ok(slot.assume_init_mut())
        }
    }

    /// Never called: fails to compile when a field is added to the world and not listed
    /// here, which is the reminder to write it in [`Self::new_in_place`].
    #[allow(dead_code)]
    fn every_field_is_written_by_new_in_place(&self) {
        let Self {
            p: _,
            nb: _,
            cell: _,
            h_ref: _,
            params: _,
            law: _,
            dt: _,
            dt_prev: _,
            alpha: _,
            frictional: _,
            rolling: _,
            control: _,
            servo: _,
            flow: _,
            stats: _,
            boundary_work: _,
            damping_loss: _,
            friction_loss: _,
            mindlin_loss: _,
            rolling_loss: _,
            step: _,
            time: _,
            r_min: _,
            r_max: _,
            vol_particles: _,
            ready: _,
            isa: _,
            poisoned: _,
            margin_band: _,
            heuristic_unsafe: _,
            converged: _,
            _backend: _,
        } = self;
    }

    /// Refuses a material with rolling resistance in a world without room for its history.
    fn rolling_capacity(params: &Params) -> Result<(), ConfigError> {
        if params.material.has_rolling_resistance() && PR < P {
            return Err(ConfigError::RollingHistory { capacity: PR, needed: P });
        }
        Ok(())
    }

    /// Adds a sphere; returns its index. Its position is wrapped into the cell.
    pub fn add_particle(&mut self, q: Particle) -> Result<usize, AddError<Particle>> {
        let i = self.p.n;
        if i >= N {
            return Err(AddError::Full(CapacityError { refused: q, capacity: N }));
        }
        let fin = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !fin(&q.position) {
            return Err(AddError::Invalid(ConfigError::NonFinite("position")));
        }
        if !fin(&q.velocity) {
            return Err(AddError::Invalid(ConfigError::NonFinite("velocity")));
        }
        if !fin(&q.spin) {
            return Err(AddError::Invalid(ConfigError::NonFinite("spin")));
        }
        if !q.radius.is_finite() {
            return Err(AddError::Invalid(ConfigError::NonFinite("radius")));
        }
        if q.radius <= 0.0 {
            return Err(AddError::Invalid(ConfigError::NonPositive("radius")));
        }
        if q.velocity.iter().any(|v| v.abs() > MAX_SPEED) {
            return Err(AddError::Invalid(ConfigError::OutOfRange {
                name: "velocity",
                value: q.velocity.iter().fold(0.0f64, |a, v| a.max(v.abs())),
                min: -MAX_SPEED,
                max: MAX_SPEED,
            }));
        }
        if q.spin.iter().any(|w| (w * q.radius).abs() > MAX_SPEED) {
            return Err(AddError::Invalid(ConfigError::OutOfRange {
                name: "spin",
                value: q.spin.iter().fold(0.0f64, |a, w| a.max(w.abs())),
                min: -MAX_SPEED / q.radius,
                max: MAX_SPEED / q.radius,
            }));
        }
        let m = crate::sphere_mass(q.radius);
        let inertia = crate::sphere_inertia(q.radius);
        if !(m.is_finite() && m > 0.0 && inertia > 0.0 && inertia.is_finite() && R::from_f64(1.0 / inertia).is_finite())
        {
            return Err(AddError::Invalid(ConfigError::OutOfRange {
                name: "radius",
                value: q.radius,
                min: 1e-12,
                max: 1e12,
            }));
        }
        let s = |f: f64| {
            let v = R::from_f64(f - libm::floor(f));
            if v >= R::ONE || v < R::ZERO {
                R::ZERO
            } else {
                v
            }
        };
        // s = h⁻¹·x (x_k/h_k in a box)
        let f = if mat3::is_diagonal(&self.cell.h) {
            let h = self.cell.sides();
            [q.position[0] / h[0], q.position[1] / h[1], q.position[2] / h[2]]
        } else {
            mat3::apply(&mat3::inverse(&self.cell.h).unwrap_or(mat3::IDENTITY), q.position)
        };
        let p = &mut self.p;
        p.sr[i][0] = s(f[0]);
        p.sr[i][1] = s(f[1]);
        p.sr[i][2] = s(f[2]);
        p.um[i][0] = R::from_f64(q.velocity[0]);
        p.um[i][1] = R::from_f64(q.velocity[1]);
        p.um[i][2] = R::from_f64(q.velocity[2]);
        p.wi[i][0] = R::from_f64(q.spin[0]);
        p.wi[i][1] = R::from_f64(q.spin[1]);
        p.wi[i][2] = R::from_f64(q.spin[2]);
        p.sr[i][LAST] = R::from_f64(q.radius);
        p.um[i][LAST] = R::from_f64(1.0 / m);
        p.wi[i][LAST] = R::from_f64(1.0 / inertia);
        p.ft[i][0] = R::ZERO;
        p.ft[i][1] = R::ZERO;
        p.ft[i][2] = R::ZERO;
        p.ft[i][T] = R::ZERO;
        p.ft[i][T + 1] = R::ZERO;
        p.ft[i][T + 2] = R::ZERO;
        p.rf[i] = crate::particles::pack_reference(p.sr[i]);
        p.n = i + 1;
        self.nb.empty_rows_from(i);
        self.r_min = self.r_min.min(q.radius);
        self.dt = self.params.time_step.resolve(self.r_min);
        self.dt_prev = self.dt;
        self.r_max = self.r_max.max(q.radius);
        self.vol_particles += m;
        self.ready = false;
        Ok(i)
    }

    /// Whether rolling torques are computed: μ_r > 0, which needs `PR` = `P`. The capacity is
    /// a constant, so in a world without rolling history (`PR` = 0, the default) this is
    /// `false` at compile time and the step carries no rolling code at all.
    #[inline(always)]
    pub(super) fn rolls(&self) -> bool {
        PR > 0 && self.rolling
    }

    /// Touching pairs of the last force evaluation (counted by the force pass: free to read).
    pub fn contact_count(&self) -> usize {
        self.stats.contacts
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.p.n
    }
    /// `true` with no particle.
    pub fn is_empty(&self) -> bool {
        self.p.n == 0
    }
    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }
    /// The cell.
    pub fn cell(&self) -> &Cell {
        &self.cell
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }
    /// t̃
    pub fn time(&self) -> f64 {
        self.time
    }
    /// The current loading.
    pub fn control(&self) -> &CellControl {
        &self.control
    }
    /// Δt̃ of the next step: [`Params::time_step`] resolved at the particles' R̃_min (∞ for
    /// [`TimeStep::FractionOfPaper`] while there is no particle), or where the adaptive
    /// schedule has taken it.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// Δt̃ of the last step taken.
    pub fn dt_prev(&self) -> f64 {
        self.dt_prev
    }
    /// α̃ in use (valid once particles are present).
    pub fn alpha(&self) -> f64 {
        self.damping_alpha()
    }
    /// α̃ acting on the spins: [`Self::alpha`] when [`Params::damp_rotations`], else 0.
    pub fn alpha_spin(&self) -> f64 {
        if self.params.damp_rotations {
            self.alpha
        } else {
            0.0
        }
    }
    /// R̃_min of the particles (∞ when empty).
    pub fn r_min(&self) -> f64 {
        self.r_min
    }
    /// R̃_max of the particles (0 when empty).
    pub fn r_max(&self) -> f64 {
        self.r_max
    }
    /// The paper's Δt̃_c = 2·R̃_min.
    pub fn dt_crit_paper(&self) -> f64 {
        dt_crit_paper_tilde(self.r_min)
    }
    /// The rigorous Δt̃_crit = 2/ω̃_b at the current contacts (∞ with none, or before the
    /// first force evaluation).
    pub fn dt_crit_rigorous(&self) -> f64 {
        stability::dt_crit_rigorous(self.omega_bound())
    }
    /// Δt̃/Δt̃_crit against the rigorous bound at the current contacts
    /// ([`stability::dt_over_dt_crit`]; 0 with no contact).
    pub fn dt_over_dt_crit(&self) -> f64 {
        stability::dt_over_dt_crit(self.dt, self.dt_crit_rigorous())
    }
    /// ω̃_b, the rigorous upper bound of the highest eigenfrequency at the current contacts,
    /// times √(1 + α_l) with local damping ([`crate::local_damping::frequency_factor`]): what
    /// the step is checked against.
    pub fn omega_bound(&self) -> f64 {
        self.stats.omega_b * crate::local_damping::frequency_factor(self.params.local_damping)
    }
    /// ω̃_b of the contacts alone (the bound of the undamped system).
    pub fn omega_bound_contacts(&self) -> f64 {
        self.stats.omega_b
    }
    /// The stress of the last force evaluation without a pass over the contacts: σ̃_xx, σ̃_yy,
    /// σ̃_zz and the symmetrised σ̃_yz, σ̃_xz, σ̃_xy (units of E, compression positive; the shear
    /// components are summed only on a general cell or under a shearing load, else 0).
    /// [`Self::measure`] gives the full tensor.
    pub fn stress_now(&self) -> ([f64; 3], [f64; 3]) {
        (self.stats.diag, self.stats.shear)
    }
    /// The error that stopped this world for good, if any (see [`StepError`]).
    pub fn poisoned(&self) -> Option<StepError> {
        self.poisoned
    }

    /// Particle i (real position in the current cell), or `None` past the end.
    pub fn particle(&self, i: usize) -> Option<Particle> {
        if i >= self.p.n {
            return None;
        }
        let p = &self.p;
        let s = [p.sr[i][0].to_f64(), p.sr[i][1].to_f64(), p.sr[i][2].to_f64()];
        let position = if mat3::is_diagonal(&self.cell.h) {
            let h = self.cell.sides();
            [s[0] * h[0], s[1] * h[1], s[2] * h[2]]
        } else {
            mat3::apply(&self.cell.h, s)
        };
        Some(Particle {
            position,
            radius: p.sr[i][LAST].to_f64(),
            velocity: [p.um[i][0].to_f64(), p.um[i][1].to_f64(), p.um[i][2].to_f64()],
            spin: [p.wi[i][0].to_f64(), p.wi[i][1].to_f64(), p.wi[i][2].to_f64()],
        })
    }
    /// Fractional position s ∈ [0, 1)³ of particle i.
    pub fn fractional(&self, i: usize) -> Option<Vec3<R>> {
        (i < self.p.n).then(|| Vec3::new(self.p.sr[i][0], self.p.sr[i][1], self.p.sr[i][2]))
    }
    /// Contact force on particle i at the last force evaluation.
    pub fn force(&self, i: usize) -> Option<Vec3<R>> {
        (i < self.p.n).then(|| Vec3::new(self.p.ft[i][0], self.p.ft[i][1], self.p.ft[i][2]))
    }
    /// Contact torque on particle i at the last force evaluation.
    pub fn torque(&self, i: usize) -> Option<Vec3<R>> {
        (i < self.p.n).then(|| Vec3::new(self.p.ft[i][T], self.p.ft[i][T + 1], self.p.ft[i][T + 2]))
    }
    /// Contacts of particle i at the last force evaluation.
    pub fn contacts_of(&self, i: usize) -> Option<usize> {
        (i < self.p.n).then(|| self.p.ft[i][NC].to_f64() as usize)
    }

    /// Changes how Δt̃ is given (validated as in [`Params::validate`]); stability is checked at
    /// the next step.
    pub fn set_time_step(&mut self, time_step: TimeStep) -> Result<(), ConfigError> {
        let mut p = self.params;
        p.time_step = time_step;
        p.validate()?;
        self.params = p;
        self.dt = time_step.resolve(self.r_min);
        if let TimeStep::Adaptive { safety } = time_step {
            // from the bound of the present contacts
            self.dt = self.adapted(safety, self.adaptive_candidate(self.dt));
        }
        self.dt_prev = self.dt;
        Ok(())
    }
    /// Changes the mass damping (validated as in [`Params::validate`]) and whether it acts on
    /// the spins, from the next step on (a stage of a loading path compressed with damping and
    /// sheared with little). α̃ is resolved at once from the particles' R̃_min.
    pub fn set_damping(&mut self, damping: Damping, damp_rotations: bool) -> Result<(), ConfigError> {
        let mut p = self.params;
        p.damping = damping;
        p.damp_rotations = damp_rotations;
        p.validate()?;
        self.params = p;
        self.alpha = self.damping_alpha();
        Ok(())
    }
    /// Changes Cundall's local damping α_l (0 ≤ α_l < 1, [`crate::local_damping`]; validated
    /// as in [`Params::validate`]) from the next step on; the step is checked against the
    /// bound it implies from then on.
    pub fn set_local_damping(&mut self, alpha: f64) -> Result<(), ConfigError> {
        let mut p = self.params;
        p.local_damping = alpha;
        p.validate()?;
        self.params = p;
        Ok(())
    }
    /// Changes the restitution e of the contact dashpots (0 < e ≤ 1, 1 for none;
    /// [`crate::dashpot`], validated as in [`crate::Material::validate`]) from the next step on. The
    /// contacts are evaluated afresh before that step (as [`Self::prepare`] does: the forces
    /// the step kicks with carry the new dashpots, and the bound it is checked against their
    /// weights); the springs' histories are kept.
    pub fn set_restitution(&mut self, e: f64) -> Result<(), ConfigError> {
        let mut p = self.params;
        p.material.restitution = e;
        p.validate()?;
        if p.material.restitution.to_bits() != self.params.material.restitution.to_bits() {
            self.params = p;
            self.law = ContactLaw::new(&p.material);
            self.ready = false;
        }
        Ok(())
    }
    /// Changes the stability policy.
    pub fn set_policy(&mut self, policy: StabilityPolicy) {
        self.params.policy = policy;
    }
    /// Sets the loading of the cell; resets the servo's memory. The particles' fluctuation
    /// velocities and spins relative to the cell's spin are kept: the affine motion of the new
    /// loading is imposed at once, as a change of strain rate is.
    pub fn set_control(&mut self, control: CellControl) -> Result<(), ConfigError> {
        control.validate()?;
        self.control = control;
        self.servo = [ServoAxis::default(); 6];
        self.converged = [false; 6];
        Ok(())
    }
    /// Changes the loading within a stage (a reversal of cyclic loading, a new target),
    /// keeping the servo's memory and convergence flags.
    pub fn adjust_control(&mut self, control: CellControl) -> Result<(), ConfigError> {
        control.validate()?;
        self.control = control;
        Ok(())
    }
    /// Takes the current cell as the strain reference (ε = 0 and F = I now).
    pub fn reset_strain_reference(&mut self) {
        self.cell.h0 = self.cell.h;
        self.cell.f = mat3::IDENTITY;
    }
    /// Zeroes the cumulative boundary work, damping, friction and Mindlin terms.
    pub fn reset_energy_terms(&mut self) {
        self.boundary_work = 0.0;
        self.damping_loss = 0.0;
        self.friction_loss = 0.0;
        self.mindlin_loss = 0.0;
        self.rolling_loss = 0.0;
    }

    fn damping_alpha(&self) -> f64 {
        self.params.damping.alpha(self.r_min)
    }

    /// The stability policy the step is checked against: the scene's, or the rigorous bound's
    /// for an adaptive step.
    fn policy(&self) -> StabilityPolicy {
        if self.params.time_step.is_adaptive() {
            StabilityPolicy::Rigorous
        } else {
            self.params.policy
        }
    }

    /// The largest step the loading allows an adaptive schedule: the cell strained by at most
    /// 0.9·[`MAX_STRAIN_PER_STEP`] (∞ for a fixed cell).
    fn strain_cap(&self) -> f64 {
        let c = &self.control;
        let r = c.axes.iter().chain(c.shear.iter()).fold(0.0f64, |m, a| match *a {
            AxisControl::Rate(r) => m.max(r.abs()),
            AxisControl::Stress { max_rate, .. } => m.max(max_rate.abs()),
        });
        let r = c.spin.iter().fold(r, |m, w| m.max(w.abs()));
        if r > 0.0 {
            0.9 * MAX_STRAIN_PER_STEP / r
        } else {
            f64::INFINITY
        }
    }

    /// The largest next step an adaptive schedule can choose after a step of `dt`: grown by
    /// [`ADAPTIVE_GROWTH`], under [`ADAPTIVE_MAX_OVER_PAPER`]·Δt̃_c and the strain cap. The
    /// force pass bounds the stiffness growth over a step this long, so the bound it finds
    /// holds for any shorter step.
    fn adaptive_candidate(&self, dt: f64) -> f64 {
        (dt * ADAPTIVE_GROWTH).min(ADAPTIVE_MAX_OVER_PAPER * self.dt_crit_paper()).min(self.strain_cap())
    }

    /// The adaptive schedule after a force evaluation that bounded the stiffness over a step
    /// of `candidate`: `safety`·2/ω̃_b, and no more than the candidate.
    fn adapted(&self, safety: f64, candidate: f64) -> f64 {
        candidate.min(safety * stability::dt_crit_rigorous(self.omega_bound()))
    }

    fn cutoff_max(&self) -> f64 {
        2.0 * self.r_max + self.params.skin
    }

    /// The minimum-image condition: every perpendicular width of the cell `h` at least twice
    /// the largest pair cut-off.
    fn check_cell(&self, h: &Mat3) -> Result<(), (usize, f64, f64)> {
        let min = 2.0 * self.cutoff_max();
        let c = Cell { h: *h, ..self.cell };
        for (k, &side) in c.widths().iter().enumerate() {
            if side.partial_cmp(&min) == Some(core::cmp::Ordering::Less) || side.is_nan() {
                return Err((k, side, min));
            }
        }
        Ok(())
    }

    /// The step needs the general form: the cell is not a box, or the loading shears or spins.
    fn is_general(&self) -> bool {
        !(mat3::is_diagonal(&self.cell.h) && self.control.is_axial())
    }
}
