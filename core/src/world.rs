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

use core::marker::PhantomData;
use core::mem::MaybeUninit;

use crate::batch::{Batch, PassConsts, LANES};
use crate::checkpoint::{CountWords, LoadFrom, SaveTo, StateVisitor};
use crate::control::{ServoAxis, ServoInput};
use crate::hertz_mindlin::{normal, ContactLaw};
use crate::isa::Isa;
use crate::neighbors::{branch, Neighbours, PositionView};
use crate::particles::{Particles, CHECKPOINT_ORDER, LAST, NC, T};
use crate::{
    alpha_tilde, dt_crit_paper_tilde, stability, AddError, AxisControl, Backend, CapacityError, Cell, CellControl,
    ConfigError, Event, Leapfrog, Libm, Material, Measures, NoObserver, Observer, Particle, Real, ServoGains,
    StabilityPolicy, StepError, Vec3, MAX_SIZE_RATIO, MAX_STRAIN_PER_STEP,
};

/// The largest speed a particle may be given (L0/T0, per component, and spin × radius):
/// 10⁶ times the elastic wave speed √(E/ρ) = 1. Beyond it energies overflow; no granular
/// scene comes within orders of magnitude of it.
pub const MAX_SPEED: f64 = 1e6;

/// First word of every checkpoint ("dimdem" + format version 3: the neighbour reference
/// packed in one word per particle).
pub const CHECKPOINT_MAGIC: u64 = 0x6469_6d64_656d_0003;

/// How the mass-damping coefficient is given (paper eq. 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// Damping ratio ξ ≥ 0: α̃ = 2·ξ·ω̃_max = 2·ξ/R̃_min (4ξ at the default L0).
    Ratio(f64),
    /// The dimensionless coefficient α̃ = α·T0 ≥ 0 directly.
    Coefficient(f64),
}

/// Dimensionless parameters of a world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// ν and μ (defaults 0.3, 0.5)
    pub material: Material,
    /// mass damping (default ξ = 0.1)
    pub damping: Damping,
    /// Δt̃ = Δt/T0 (default 0.2, a fifth of the paper's Δt̃_c at the default L0)
    pub dt: f64,
    /// stability policy (default [`StabilityPolicy::Paper`])
    pub policy: StabilityPolicy,
    /// Verlet skin (L0, default 0.1): pairs within R_i + R_j + skin are listed
    pub skin: f64,
    /// servo gains (dimensionless)
    pub servo: ServoGains,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            material: Material::default(),
            damping: Damping::Ratio(0.1),
            dt: 0.2,
            policy: StabilityPolicy::Paper,
            skin: 0.1,
            servo: ServoGains::default(),
        }
    }
}

impl Params {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.material.validate()?;
        let nonneg = |name, v: f64| {
            if !v.is_finite() {
                Err(ConfigError::NonFinite(name))
            } else if v < 0.0 {
                Err(ConfigError::OutOfRange { name, value: v, min: 0.0, max: f64::INFINITY })
            } else {
                Ok(())
            }
        };
        match self.damping {
            Damping::Ratio(x) => nonneg("damping_ratio", x)?,
            Damping::Coefficient(a) => nonneg("alpha", a)?,
        }
        let positive = |name, v: f64| {
            if !v.is_finite() {
                Err(ConfigError::NonFinite(name))
            } else if v <= 0.0 {
                Err(ConfigError::NonPositive(name))
            } else {
                Ok(())
            }
        };
        positive("dt", self.dt)?;
        positive("skin", self.skin)?;
        positive("servo_relaxation", self.servo.relaxation)?;
        positive("servo_integral_ratio", self.servo.integral_ratio)?;
        Ok(())
    }
}

/// What the last force evaluation found.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Stats {
    /// σ̃_kk (the full tensor and the other measures are computed on demand by `measure`)
    diag: [f64; 3],
    /// affine stiffness M_k (evaluated only while an axis is stress-controlled)
    modulus: [f64; 3],
    omega_b: f64,
    contacts: usize,
    sliding: usize,
}

/// Sums of one force pass, accumulated in list order.
#[derive(Debug, Clone, Copy, Default)]
struct PassSums<R> {
    /// Σ −f_k·d_k per axis (the diagonal stress times the volume)
    sd: [R; 3],
    /// the affine modulus times the volume, per axis (only while a servo runs)
    md: [R; 3],
    contacts: usize,
    sliding: usize,
    friction: R,
    mindlin: R,
}

/// Sums over the contacts for [`World::measure`].
#[derive(Debug, Clone, Copy)]
struct ContactSums {
    stress: [[f64; 3]; 3],
    elastic: f64,
    sum_fc: f64,
    max_overlap: f64,
}

/// Integration constants shared by the dry run and the commit.
#[derive(Debug, Clone, Copy)]
struct Kin<R> {
    lf: Leapfrog<R>,
    /// 2/(h_old + h_new) per axis, and 0 in the padding lane
    inv_h: [R; 4],
    frictional: bool,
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

/// `a[AT..AT + 4] += v` (AT is 0 or 4), written as one operation on the group so that it
/// vectorises.
#[inline(always)]
fn add4<R: Real, const AT: usize>(a: &mut [R; 8], v: [R; 4]) {
    const { assert!(AT == 0 || AT == T) };
    for c in 0..4 {
        a[AT + c] += v[c];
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
fn advance<R: Real, const N: usize>(p: &Particles<R, N>, k: &Kin<R>, i: usize) -> Advanced<R> {
    if k.frictional {
        advance_with::<R, N, true>(p, k, i)
    } else {
        advance_with::<R, N, false>(p, k, i)
    }
}

/// [`advance`] with the frictional switch known at compile time (no branch in the loops).
#[inline(always)]
fn advance_with<R: Real, const N: usize, const FRICTION: bool>(
    p: &Particles<R, N>,
    k: &Kin<R>,
    i: usize,
) -> Advanced<R> {
    // whole groups of four, the last lane carrying 1/m̃, 1/Ĩ or r̃ through unchanged, so that
    // each line is one vector operation on the group (the padding lane's arithmetic is
    // discarded by the selects)
    let (um, ft, sr) = (p.um[i], p.ft[i], p.sr[i]);
    let im = um[LAST];
    let mut u = [R::ZERO; 4];
    let mut s = [R::ZERO; 4];
    let mut du = R::ZERO;
    for c in 0..4 {
        let uc = k.lf.kick(um[c], ft[c] * im);
        let d = k.lf.dt * uc;
        let sc = wrap01(sr[c] + d * k.inv_h[c]);
        u[c] = if c == LAST { um[c] } else { uc };
        s[c] = if c == LAST { sr[c] } else { sc };
        if c != LAST {
            du += d.abs();
        }
    }
    let (w, spin_du) = if FRICTION {
        let wi = p.wi[i];
        let ii = wi[LAST];
        let mut w = [R::ZERO; 4];
        let mut sum = R::ZERO;
        for c in 0..4 {
            let wc = k.lf.kick(wi[c], ft[T + c] * ii);
            w[c] = if c == LAST { wi[c] } else { wc };
            if c != LAST {
                sum += wc.abs();
            }
        }
        (w, sum * sr[LAST] * k.lf.dt)
    } else {
        (p.wi[i], R::ZERO)
    };
    Advanced { u, w, s, du, spin_du }
}

struct Current<'a, R, const N: usize>(&'a Particles<R, N>);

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

struct Predicted<'a, R, const N: usize>(&'a Particles<R, N>, &'a Kin<R>);

impl<R: Real, const N: usize> PositionView<R> for Predicted<'_, R, N> {
    #[inline(always)]
    fn s(&self, i: usize) -> [R; 3] {
        let s = advance(self.0, self.1, i).s;
        [s[0], s[1], s[2]]
    }
    #[inline(always)]
    fn r(&self, i: usize) -> R {
        self.0.sr[i][LAST]
    }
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

/// A DEM world of at most `N` spheres and `P` neighbour pairs, in precision `R` with square
/// roots from backend `B`.
///
/// Memory is fixed by the capacities: `size_of::<World<R, N, P>>()` is about
/// `N·(20·size_of::<R>() + 24) + P·(4 + 3·size_of::<R>())` bytes (the `BYTES` constant is
/// exact). `P` must hold the neighbour pairs of the densest state the scene reaches (about
/// 4–6 per particle for a dense packing with the default skin).
#[derive(Debug, Clone)]
pub struct World<R: Real, const N: usize, const P: usize, B: Backend<R> = Libm> {
    p: Particles<R, N>,
    nb: Neighbours<R, N, P>,
    cell: Cell,
    h_ref: [f64; 3],
    params: Params,
    law: ContactLaw<R>,
    alpha: f64,
    frictional: bool,
    control: CellControl,
    servo: [ServoAxis; 3],
    rates: [f64; 3],
    stats: Stats,
    boundary_work: f64,
    damping_loss: f64,
    friction_loss: f64,
    mindlin_loss: f64,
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
    converged: [bool; 3],
    _backend: PhantomData<B>,
}

impl<R: Real, const N: usize, const P: usize, B: Backend<R>> World<R, N, P, B> {
    /// The exact static footprint of this world type in bytes.
    pub const BYTES: usize = core::mem::size_of::<Self>();
    /// Bytes per particle of the particle arrays and the grid, without the pair list.
    pub const BYTES_PER_PARTICLE_BASE: usize = 20 * R::BYTES + 8 + 4 * 4;
    /// Bytes per neighbour pair (index and tangential history).
    pub const BYTES_PER_PAIR: usize = 4 + 3 * R::BYTES;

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
        const {
            assert!(N >= 1, "capacity N must be at least 1");
            assert!(N < u32::MAX as usize && P < u32::MAX as usize, "capacities must fit in u32");
        }
        params.validate()?;
        let cell = Cell::new(cell)?;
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
            addr_of_mut!((*w).params).write(params);
            addr_of_mut!((*w).alpha).write(0.0);
            addr_of_mut!((*w).control).write(CellControl::fixed());
            addr_of_mut!((*w).servo).write([ServoAxis::default(); 3]);
            addr_of_mut!((*w).rates).write([0.0; 3]);
            addr_of_mut!((*w).stats).write(Stats::default());
            addr_of_mut!((*w).boundary_work).write(0.0);
            addr_of_mut!((*w).damping_loss).write(0.0);
            addr_of_mut!((*w).friction_loss).write(0.0);
            addr_of_mut!((*w).mindlin_loss).write(0.0);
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
            addr_of_mut!((*w).converged).write([false; 3]);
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
            alpha: _,
            frictional: _,
            control: _,
            servo: _,
            rates: _,
            stats: _,
            boundary_work: _,
            damping_loss: _,
            friction_loss: _,
            mindlin_loss: _,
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
        let s = |x: f64, h: f64| {
            let f = x / h;
            let v = R::from_f64(f - libm::floor(f));
            if v >= R::ONE || v < R::ZERO {
                R::ZERO
            } else {
                v
            }
        };
        let h = self.cell.h;
        let p = &mut self.p;
        p.sr[i][0] = s(q.position[0], h[0]);
        p.sr[i][1] = s(q.position[1], h[1]);
        p.sr[i][2] = s(q.position[2], h[2]);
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
        self.r_max = self.r_max.max(q.radius);
        self.vol_particles += m;
        self.ready = false;
        Ok(i)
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
    /// α̃ in use (valid once particles are present).
    pub fn alpha(&self) -> f64 {
        self.damping_alpha()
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
        stability::dt_crit_rigorous(self.stats.omega_b)
    }
    /// ω̃_b, the rigorous upper bound of the highest eigenfrequency at the current contacts.
    pub fn omega_bound(&self) -> f64 {
        self.stats.omega_b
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
        let h = self.cell.h;
        Some(Particle {
            position: [p.sr[i][0].to_f64() * h[0], p.sr[i][1].to_f64() * h[1], p.sr[i][2].to_f64() * h[2]],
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

    /// Changes Δt̃ (> 0, finite). Stability is checked at the next step.
    pub fn set_dt(&mut self, dt: f64) -> Result<(), ConfigError> {
        let mut p = self.params;
        p.dt = dt;
        p.validate()?;
        self.params = p;
        Ok(())
    }
    /// Changes the stability policy.
    pub fn set_policy(&mut self, policy: StabilityPolicy) {
        self.params.policy = policy;
    }
    /// Sets the loading of the cell; resets the servo's memory.
    pub fn set_control(&mut self, control: CellControl) -> Result<(), ConfigError> {
        control.validate()?;
        self.control = control;
        self.servo = [ServoAxis::default(); 3];
        self.converged = [false; 3];
        Ok(())
    }
    /// Takes the current cell as the strain reference (ε = 0 now).
    pub fn reset_strain_reference(&mut self) {
        self.cell.h0 = self.cell.h;
    }
    /// Zeroes the cumulative boundary work, damping, friction and Mindlin terms.
    pub fn reset_energy_terms(&mut self) {
        self.boundary_work = 0.0;
        self.damping_loss = 0.0;
        self.friction_loss = 0.0;
        self.mindlin_loss = 0.0;
    }

    fn damping_alpha(&self) -> f64 {
        match self.params.damping {
            Damping::Coefficient(a) => a,
            Damping::Ratio(xi) => {
                if self.r_min.is_finite() {
                    alpha_tilde(xi, self.r_min)
                } else {
                    0.0
                }
            }
        }
    }

    fn cutoff_max(&self) -> f64 {
        2.0 * self.r_max + self.params.skin
    }

    fn check_cell(&self, h: [f64; 3]) -> Result<(), (usize, f64, f64)> {
        let min = 2.0 * self.cutoff_max();
        for (k, &side) in h.iter().enumerate() {
            if side.partial_cmp(&min) == Some(core::cmp::Ordering::Less) || side.is_nan() {
                return Err((k, side, min));
            }
        }
        Ok(())
    }

    fn real_h(h: [f64; 3]) -> [R; 3] {
        [R::from_f64(h[0]), R::from_f64(h[1]), R::from_f64(h[2])]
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
        let approach = self.approach_now();
        self.force_pass(R::ZERO, R::from_f64(self.params.dt), approach);
        self.ready = true;
        Ok(())
    }

    /// How much closer two listed particles can come in one step at the present velocities
    /// (the next step's velocities are not known yet; this step's are the estimate): twice the
    /// largest L1 displacement plus the cell's largest compression across a pair cut-off.
    fn approach_now(&self) -> R {
        let p = &self.p;
        let dt = R::from_f64(self.params.dt);
        let mut m = R::ZERO;
        for i in 0..p.n {
            m = m.max((p.um[i][0].abs() + p.um[i][1].abs() + p.um[i][2].abs()) * dt);
        }
        R::from_f64(2.0 * m.to_f64() + self.strain_approach(self.rates, self.params.dt))
    }

    fn strain_approach(&self, rates: [f64; 3], dt: f64) -> f64 {
        let r = rates.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        r * dt * self.cutoff_max()
    }

    /// Kinetic energy at the integer step: the half-step velocity u(n−½) synchronised with
    /// the new force, u(n) = [u(n−½) + ½Δt̃·F(n)/m̃]/(1 + ½α̃Δt̃) (likewise ω), so that
    /// kinetic and elastic energy refer to the same instant and the balance closes to O(Δt̃²).
    fn kinetic_now(&self) -> f64 {
        let p = &self.p;
        let dt = self.params.dt;
        let half = 0.5 * dt;
        let den = 1.0 + 0.5 * self.alpha * dt;
        let mut ke = 0.0f64;
        for i in 0..p.n {
            let r = p.sr[i][LAST].to_f64();
            let m = crate::sphere_mass(r);
            let inertia = crate::sphere_inertia(r);
            let sync = |v: R, f: R, inv: R| (v.to_f64() + half * f.to_f64() * inv.to_f64()) / den;
            let u = [
                sync(p.um[i][0], p.ft[i][0], p.um[i][LAST]),
                sync(p.um[i][1], p.ft[i][1], p.um[i][LAST]),
                sync(p.um[i][2], p.ft[i][2], p.um[i][LAST]),
            ];
            let u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
            let w2 = if self.frictional {
                let w = [
                    sync(p.wi[i][0], p.ft[i][T], p.wi[i][LAST]),
                    sync(p.wi[i][1], p.ft[i][T + 1], p.wi[i][LAST]),
                    sync(p.wi[i][2], p.ft[i][T + 2], p.wi[i][LAST]),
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

    /// One step of Δt̃, reporting events to `obs`. On `Err`, nothing changed.
    ///
    /// Runs the copy of the step compiled for [`Self::isa`]; the results do not depend on it.
    pub fn step_with<O: Observer>(&mut self, obs: &mut O) -> Result<(), StepError> {
        // SAFETY (both calls): `isa` is `Avx2` or `Avx512` only where `Isa::available()` found
        // those instructions on this processor and their registers saved by the operating
        // system: `new_in_place` and `set_isa`, the only writers of the field, both check it.
        #[cfg(target_arch = "x86_64")]
        match self.isa {
            #[allow(unsafe_code)]
            Isa::Avx2 => return unsafe { self.step_avx2(obs) },
            #[allow(unsafe_code)]
            Isa::Avx512 => return unsafe { self.step_avx512(obs) },
            Isa::Baseline => {}
        }
        self.step_body(obs)
    }

    /// [`Self::step_body`] compiled for AVX-512 (the x86-64-v4 set).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,avx512vl,avx512dq,avx512bw,avx512cd")]
    #[inline(never)]
    fn step_avx512<O: Observer>(&mut self, obs: &mut O) -> Result<(), StepError> {
        self.step_body(obs)
    }

    /// [`Self::step_body`] compiled for AVX2 (everything it calls on the hot path is inlined
    /// into it, so all of it is).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    fn step_avx2<O: Observer>(&mut self, obs: &mut O) -> Result<(), StepError> {
        self.step_body(obs)
    }

    /// The instruction set the step runs with (by default [`Isa::best`] of this machine).
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Chooses the instruction set of the step; refuses one this machine lacks. The results
    /// are bit-identical either way: this is for measuring and for checking that claim.
    pub fn set_isa(&mut self, isa: Isa) -> Result<(), ConfigError> {
        if !isa.available() {
            return Err(ConfigError::Unsupported { name: "isa", value: isa.name() });
        }
        self.isa = isa;
        Ok(())
    }

    #[inline(always)]
    fn step_body<O: Observer>(&mut self, obs: &mut O) -> Result<(), StepError> {
        self.prepare()?;
        let dt = self.params.dt;
        if let Err(e) = stability::check(self.params.policy, dt, self.dt_crit_paper(), self.stats.omega_b) {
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
        let kin = Kin { lf: Leapfrog::new(dt, self.alpha), inv_h, frictional: self.frictional };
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
        let rounding = h_new.iter().fold(0.0f64, |a, &x| a.max(x)) * crate::particles::REFERENCE_ERROR;
        let rebuild = 2.0 * (max_disp + rounding) + shrink * self.cutoff_max() >= skin;
        let skin_r = R::from_f64(skin);
        if rebuild {
            let view = Predicted(&self.p, &kin);
            self.nb.build_grid(&view, n, h_new, self.cutoff_max());
            self.nb.count(&view, n, hr, skin_r, self.frictional)?;
        }
        // commit
        let alpha_dt = R::from_f64(self.alpha * dt);
        let damp = self.commit_kinematics(&kin, alpha_dt > R::ZERO);
        self.damping_loss += alpha_dt.to_f64() * damp;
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
        let approach = R::from_f64(2.0 * max_du.to_f64() + self.strain_approach(rates, dt));
        self.force_pass(R::from_f64(dt), R::from_f64(dt), approach);
        // boundary work, trapezoidal: V·Σ_k σ_kk·Δε_k with Δε_k = rate_k·Δt̃
        let v_mid = 0.5 * (v_old + self.cell.volume());
        for k in 0..3 {
            self.boundary_work += v_mid * 0.5 * (sigma_old[k] + self.stats.diag[k]) * rates[k] * dt;
        }
        self.emit(obs);
        Ok(())
    }

    /// The kinematics of the step, computed without writing anything: refuses non-finite
    /// velocities or spins and particles moving more than R̃_min, and returns the largest
    /// squared (Euclidean) displacement from the neighbour reference and the largest L1 step
    /// of any particle. One branch-free loop, so that it vectorises; the first offending
    /// particle is found by a second, scalar scan only when one exists.
    #[inline(always)]
    fn dry_run(&self, kin: &Kin<R>, hr: [R; 3]) -> Result<(R, R), StepError> {
        if kin.frictional {
            self.dry_run_with::<true>(kin, hr)
        } else {
            self.dry_run_with::<false>(kin, hr)
        }
    }

    #[inline(always)]
    fn dry_run_with<const FRICTION: bool>(&self, kin: &Kin<R>, hr: [R; 3]) -> Result<(R, R), StepError> {
        let n = self.p.n.min(N);
        let limit = R::from_f64(self.r_min);
        // maxima of values ≥ 0 taken on their bit patterns (the order of IEEE numbers ≥ 0 is
        // that of their bits), which vectorises where a float max reduction does not
        let (mut bad, mut md, mut mu) = (false, 0u64, 0u64);
        for i in 0..n {
            let a = advance_with::<R, N, FRICTION>(&self.p, kin, i);
            bad |= !a.acceptable(limit);
            md = md.max(self.p.displacement2_from_reference(i, a.s, hr).to_bits_u64());
            mu = mu.max(a.du.to_bits_u64());
        }
        if bad {
            return Err(self.first_refusal(kin));
        }
        Ok((R::from_bits_u64(md), R::from_bits_u64(mu)))
    }

    /// The refusal of the first particle (in index order) whose step the dry run rejects:
    /// the same test, [`Advanced::acceptable`], then which part of it failed.
    #[cold]
    fn first_refusal(&self, kin: &Kin<R>) -> StepError {
        let limit = R::from_f64(self.r_min);
        for i in 0..self.p.n.min(N) {
            let a = advance(&self.p, kin, i);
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

    /// Writes the step's velocities, spins and positions; returns Σ m̃|ū|² + Ĩ|ω̄|² over the
    /// particles (ū the step's mean velocity) when `damped`, for the damping loss. The terms
    /// go through the stability weights `wb` as scratch (dead until the force pass that
    /// follows rewrites them), so that the loop is a pure map and vectorises; the sum is then
    /// taken in index order, in `f64`.
    #[inline(always)]
    fn commit_kinematics(&mut self, kin: &Kin<R>, damped: bool) -> f64 {
        match (damped, kin.frictional) {
            (true, true) => self.commit_with::<true, true>(kin),
            (true, false) => self.commit_with::<true, false>(kin),
            (false, true) => self.commit_with::<false, true>(kin),
            (false, false) => self.commit_with::<false, false>(kin),
        }
    }

    #[inline(always)]
    fn commit_with<const DAMPED: bool, const FRICTION: bool>(&mut self, kin: &Kin<R>) -> f64 {
        let n = self.p.n.min(N);
        let p = &mut self.p;
        for i in 0..n {
            let a = advance_with::<R, N, FRICTION>(p, kin, i);
            if DAMPED {
                let r = p.sr[i][LAST].to_f64();
                let ub =
                    [(p.um[i][0] + a.u[0]) * R::HALF, (p.um[i][1] + a.u[1]) * R::HALF, (p.um[i][2] + a.u[2]) * R::HALF];
                let wb =
                    [(p.wi[i][0] + a.w[0]) * R::HALF, (p.wi[i][1] + a.w[1]) * R::HALF, (p.wi[i][2] + a.w[2]) * R::HALF];
                let u2 = (ub[0] * ub[0] + ub[1] * ub[1] + ub[2] * ub[2]).to_f64();
                let w2 = (wb[0] * wb[0] + wb[1] * wb[1] + wb[2] * wb[2]).to_f64();
                p.ft[i][LAST] = R::from_f64(crate::sphere_mass(r) * u2 + crate::sphere_inertia(r) * w2);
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

    #[inline(always)]
    fn emit<O: Observer>(&mut self, obs: &mut O) {
        let dt = self.params.dt;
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
    fn force_pass(&mut self, dt_hist: R, dt_next: R, approach: R) {
        let n = self.p.n;
        let h = Self::real_h(self.cell.h);
        // velocity gradient of the cell (extension positive)
        let grad = [R::from_f64(-self.rates[0]), R::from_f64(-self.rates[1]), R::from_f64(-self.rates[2])];
        let law = self.law;
        {
            let p = &mut self.p;
            for i in 0..n {
                p.ft[i] = [R::ZERO; 8];
            }
        }
        let servo = self.control.axes.iter().any(|a| matches!(a, AxisControl::Stress { .. }));
        let consts = PassConsts { law, dt_hist, dt_next };
        let mut acc = PassSums::<R>::default();
        let mut batch = Batch::<R>::new();
        let grad_v = Vec3::from_array(grad);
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
                let d = branch(si, [sj[0], sj[1], sj[2]], h);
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
                    self.flush(&mut batch, &consts, servo, approach, grad_v, &mut acc);
                }
                if gap.len == LANES {
                    self.gaps(&mut gap, approach, dt_next, grad_v);
                }
            }
        }
        if gap.len > 0 {
            self.gaps(&mut gap, approach, dt_next, grad_v);
        }
        if batch.len > 0 {
            self.flush(&mut batch, &consts, servo, approach, grad_v, &mut acc);
        }
        let PassSums { sd, md, contacts, sliding, friction, mindlin } = acc;
        let inv_v = 1.0 / self.cell.volume();
        let mut s = Stats::default();
        for k in 0..3 {
            s.diag[k] = sd[k].to_f64() * inv_v;
            s.modulus[k] = md[k].to_f64() * inv_v;
        }
        let mut wmax = R::ZERO;
        for i in 0..n {
            wmax = wmax.max(self.p.ft[i][LAST]);
        }
        s.omega_b = crate::math::sqrt64(wmax.to_f64());
        s.contacts = contacts;
        s.sliding = sliding;
        self.friction_loss += friction.to_f64();
        self.mindlin_loss += mindlin.to_f64();
        self.stats = s;
    }

    /// A listed pair that does not touch: its history (if any) is dropped, and if it may
    /// touch during the next step its stiffness at the deepest overlap it can reach enters
    /// the stability bound.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn apart(&mut self, q: usize, i: usize, j: usize, d: Vec3<R>, d2: R, approach: R, dt_next: R, grad: Vec3<R>) {
        let frictional = self.frictional;
        if frictional {
            self.nb.hx[q] = R::ZERO;
            self.nb.hy[q] = R::ZERO;
            self.nb.hz[q] = R::ZERO;
        }
        let p = &mut self.p;
        let (ri, rj) = (p.sr[i][LAST], p.sr[j][LAST]);
        let reach = ri + rj + approach;
        if !(approach > R::ZERO && d2 < reach * reach) {
            return;
        }
        // closing speed along the line of centres, twice over the step
        let dist = d2.sqrt_exact();
        let v = Vec3::new(p.um[j][0] - p.um[i][0], p.um[j][1] - p.um[i][1], p.um[j][2] - p.um[i][2]) + d.hadamard(grad);
        let closing = -(v.dot(d)) / dist;
        let dp = ri + rj + R::TWO * closing.max(R::ZERO) * dt_next - dist;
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
            let w = stability::contact_weight(kn, kt, p.um[i][LAST], p.um[j][LAST], rot.0, rot.1);
            p.ft[i][LAST] += w;
            p.ft[j][LAST] += w;
        }
    }

    /// The rest of a batch's inputs, read from the particles and the list by index: the
    /// relative velocity u_j − u_i + d ⊙ ∇v, the inverse masses and, with friction, the spins,
    /// inverse inertias and stored tangential forces.
    #[inline(always)]
    fn gather(&self, batch: &mut Batch<R>, grad: Vec3<R>) {
        let p = &self.p;
        let frictional = self.frictional;
        for l in 0..batch.len.min(LANES) {
            let (q, i, j) = (batch.slot[l] as usize, batch.pi[l] as usize, batch.pj[l] as usize);
            let (ui, uj) = (p.um[i], p.um[j]);
            let d = Vec3::new(batch.dx[l], batch.dy[l], batch.dz[l]);
            let v = Vec3::new(uj[0], uj[1], uj[2]) - Vec3::new(ui[0], ui[1], ui[2]) + d.hadamard(grad);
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
                batch.hx[l] = self.nb.hx[q];
                batch.hy[l] = self.nb.hy[q];
                batch.hz[l] = self.nb.hz[q];
            }
        }
    }

    /// The listed pairs of a gap buffer, which do not touch: see [`Self::apart`].
    #[inline(always)]
    fn gaps(&mut self, gap: &mut Gap<R>, approach: R, dt_next: R, grad: Vec3<R>) {
        for m in 0..gap.len.min(LANES) {
            let (q, i, j) = (gap.slot[m] as usize, gap.pi[m] as usize, gap.pj[m] as usize);
            let [dx, dy, dz, d2] = gap.d[m];
            self.apart(q, i, j, Vec3::new(dx, dy, dz), d2, approach, dt_next, grad);
        }
        gap.len = 0;
    }

    /// Evaluates a batch of touching pairs and adds the results to the particles, the list
    /// and the sums, in batch order (the order of the list).
    #[inline(always)]
    fn flush(
        &mut self,
        batch: &mut Batch<R>,
        consts: &PassConsts<R>,
        servo: bool,
        approach: R,
        grad: Vec3<R>,
        acc: &mut PassSums<R>,
    ) {
        self.gather(batch, grad);
        if self.frictional {
            batch.evaluate::<B, true>(consts);
        } else {
            batch.evaluate::<B, false>(consts);
        }
        let frictional = self.frictional;
        // the sums live in registers over the batch (through `acc` they would be a chain of
        // stores and reloads, one per contact)
        let PassSums { mut sd, mut md, mut contacts, mut sliding, mut friction, mut mindlin } = *acc;
        for l in 0..batch.len.min(LANES) {
            let (q, i, j) = (batch.slot[l] as usize, batch.pi[l] as usize, batch.pj[l] as usize);
            if !batch.valid[l] {
                // touching before rounding, apart after it
                let d = Vec3::new(batch.dx[l], batch.dy[l], batch.dz[l]);
                self.apart(q, i, j, d, batch.d2[l], approach, consts.dt_next, grad);
                continue;
            }
            let p = &mut self.p;
            let (fx, fy, fz) = (batch.fx[l], batch.fy[l], batch.fz[l]);
            let w = batch.weight[l];
            // force and weight as one group of four (x − f ≡ x + (−f) bit for bit)
            add4::<R, 0>(&mut p.ft[i], [fx, fy, fz, w]);
            add4::<R, 0>(&mut p.ft[j], [-fx, -fy, -fz, w]);
            if frictional {
                let (nx, ny, nz) = (batch.nfx[l], batch.nfy[l], batch.nfz[l]);
                let (ai, aj) = (batch.ai[l], batch.aj[l]);
                // torque and contact count
                add4::<R, T>(&mut p.ft[i], [nx * ai, ny * ai, nz * ai, R::ONE]);
                add4::<R, T>(&mut p.ft[j], [nx * aj, ny * aj, nz * aj, R::ONE]);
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
            if servo {
                let na = [batch.nx[l], batch.ny[l], batch.nz[l]];
                for k in 0..3 {
                    let n2 = na[k] * na[k];
                    md[k] += batch.d2[l] * n2 * (batch.kn[l] * n2 + batch.kt[l] * (R::ONE - n2));
                }
            }
            contacts += 1;
        }
        *acc = PassSums { sd, md, contacts, sliding, friction, mindlin };
        batch.len = 0;
    }

    /// The measures that need a pass over the contacts, computed on demand (read-only, from
    /// the positions and the stored tangential forces, which are exactly those the last force
    /// evaluation applied): the full stress tensor, the elastic energy, Σ|f_c| and the
    /// largest overlap.
    fn contact_sums(&self) -> ContactSums {
        let p = &self.p;
        let h = Self::real_h(self.cell.h);
        let law = self.law;
        let mut st = [[0.0f64; 3]; 3];
        let (mut elastic, mut sum_fc, mut max_overlap) = (0.0f64, 0.0f64, 0.0f64);
        for i in 0..p.n {
            let (a, b) = self.nb.row(i);
            for q in a..b {
                let j = self.nb.j[q] as usize;
                let d = branch(Current(p).s(i), Current(p).s(j), h);
                let Some(c) = normal::<R, B>(&law, d, d.norm2(), p.sr[i][LAST], p.sr[j][LAST]) else { continue };
                let ft =
                    if self.frictional { Vec3::new(self.nb.hx[q], self.nb.hy[q], self.nb.hz[q]) } else { Vec3::ZERO };
                let f = c.n * (-c.f_n) + ft;
                let (fa, da) = (f.to_array().map(Real::to_f64), d.to_array().map(Real::to_f64));
                for k in 0..3 {
                    for l in 0..3 {
                        st[k][l] -= fa[k] * da[l];
                    }
                }
                let k_t = 8.0 * law.g_star.to_f64() * c.sr.to_f64();
                elastic += 0.4 * c.f_n.to_f64() * c.delta.to_f64();
                if k_t > 0.0 {
                    elastic += ft.norm2().to_f64() / (2.0 * k_t);
                }
                sum_fc += crate::math::sqrt64(f.norm2().to_f64());
                max_overlap = max_overlap.max(c.delta.to_f64() / p.sr[i][LAST].min(p.sr[j][LAST]).to_f64());
            }
        }
        let inv_v = 1.0 / self.cell.volume();
        ContactSums { stress: st.map(|r| r.map(|x| x * inv_v)), elastic, sum_fc, max_overlap }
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
        let strain = self.cell.strain();
        Measures {
            step: self.step,
            time: self.time,
            stress: sums.stress,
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
            cell: self.cell.h,
            rates: self.rates,
            kinetic: self.kinetic_now(),
            elastic: sums.elastic,
            boundary_work: self.boundary_work,
            damping_loss: self.damping_loss,
            friction_loss: self.friction_loss,
            mindlin_loss: self.mindlin_loss,
            dt: self.params.dt,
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
        let mut header = [CHECKPOINT_MAGIC, N as u64, P as u64, R::BYTES as u64, u64::from(B::NAME == "micromath")];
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
        }
        for k in 0..3 {
            wf(v, &mut self.cell.h[k]);
            wf(v, &mut self.cell.h0[k]);
            wf(v, &mut self.h_ref[k]);
            wf(v, &mut self.rates[k]);
            wf(v, &mut self.servo[k].integral);
            wb(v, &mut self.converged[k]);
            wf(v, &mut self.stats.modulus[k]);
            wf(v, &mut self.stats.diag[k]);
            let (mut tag, mut a, mut b) = match self.control.axes[k] {
                AxisControl::Rate(r) => (0u64, r, 0.0),
                AxisControl::Stress { target, max_rate } => (1u64, target, max_rate),
            };
            w64(v, &mut tag);
            wf(v, &mut a);
            wf(v, &mut b);
            self.control.axes[k] =
                if tag == 0 { AxisControl::Rate(a) } else { AxisControl::Stress { target: a, max_rate: b } };
        }
        let pr = &mut self.params;
        wf(v, &mut pr.material.poisson);
        wf(v, &mut pr.material.friction);
        let (mut tag, mut d) = match pr.damping {
            Damping::Ratio(x) => (0u64, x),
            Damping::Coefficient(a) => (1u64, a),
        };
        w64(v, &mut tag);
        wf(v, &mut d);
        pr.damping = if tag == 0 { Damping::Ratio(d) } else { Damping::Coefficient(d) };
        wf(v, &mut pr.dt);
        let mut pol = u64::from(pr.policy == StabilityPolicy::Rigorous);
        w64(v, &mut pol);
        pr.policy = if pol == 0 { StabilityPolicy::Paper } else { StabilityPolicy::Rigorous };
        wf(v, &mut pr.skin);
        wf(v, &mut pr.servo.relaxation);
        wf(v, &mut pr.servo.integral_ratio);
        for x in [
            &mut self.alpha,
            &mut self.stats.omega_b,
            &mut self.boundary_work,
            &mut self.damping_loss,
            &mut self.friction_loss,
            &mut self.mindlin_loss,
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
        self.control.validate()?;
        Cell::new(self.cell.h)?;
        Cell::new(self.cell.h0)?;
        let n = self.p.n;
        let mut prev = 0u32;
        for i in 0..n {
            let e = self.nb.end[i];
            if e < prev || e as usize > self.nb.len {
                return Err(bad);
            }
            for q in prev as usize..e as usize {
                let j = self.nb.j[q] as usize;
                if j <= i || j >= n {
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
        self.poisoned = None;
        Ok(())
    }

    /// A 64-bit FNV-1a digest of the full state's bits (cell, step, positions, velocities,
    /// spins, pair list and histories), for determinism checks.
    pub fn checksum(&self) -> u64 {
        let mut hsh = crate::checkpoint::Digest::new();
        hsh.word(self.p.n as u64);
        hsh.word(self.step);
        for k in 0..3 {
            hsh.word(self.cell.h[k].to_bits());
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
        }
        hsh.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(params: Params, gap: f64) -> World<f64, 2, 4> {
        let mut w = World::new(params, [10.0, 10.0, 10.0]).unwrap();
        w.add_particle(Particle { position: [4.0, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
        w.add_particle(Particle { position: [5.0 + gap, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
        w
    }

    #[test]
    fn the_dry_run_names_the_first_particle_that_moves_too_far() {
        // (particle, velocity, spin) -> which refusal; the others are at rest, apart
        let params = Params { dt: 0.5, damping: Damping::Ratio(0.0), ..Params::default() };
        // (the moving particle, its velocity, its spin, the particle refused or none)
        type Case = (usize, [f64; 3], [f64; 3], Option<usize>);
        let cases: [Case; 5] = [
            (1, [0.9, 0.0, 0.0], [0.0; 3], None),     // 0.45 < R_min = 0.5: accepted
            (1, [1.1, 0.0, 0.0], [0.0; 3], Some(1)),  // 0.55 > 0.5: refused
            (2, [0.6, -0.6, 0.0], [0.0; 3], Some(2)), // L1 step 0.6
            (0, [0.0; 3], [0.0, 0.0, 2.2], Some(0)),  // surface 2.2·0.5·0.5 = 0.55
            (2, [0.0; 3], [0.0, 1.9, 0.0], None),     // 0.475: accepted
        ];
        for (k, v, w, expect) in cases {
            let mut world = World::<f64, 3, 8>::new(params, [10.0; 3]).unwrap();
            for i in 0..3 {
                let (velocity, spin) = if i == k { (v, w) } else { ([0.0; 3], [0.0; 3]) };
                let q = Particle { position: [1.0 + 3.0 * i as f64, 5.0, 5.0], radius: 0.5, velocity, spin };
                world.add_particle(q).unwrap();
            }
            world.prepare().unwrap();
            let before = world.checksum();
            match (world.step(), expect) {
                (Ok(()), None) => {}
                (Err(StepError::TooFast { particle, displacement, limit }), Some(i)) => {
                    assert_eq!(particle, i, "case {k} {v:?} {w:?}");
                    assert!(displacement > limit && limit == 0.5);
                    assert_eq!(world.checksum(), before, "a refused step changed the state");
                }
                (r, e) => panic!("case {k} {v:?} {w:?}: {r:?}, expected {e:?}"),
            }
        }
        // two offenders: the lower index is named (the scalar scan runs in index order)
        let mut world = World::<f64, 3, 8>::new(params, [10.0; 3]).unwrap();
        for i in 0..3 {
            let velocity = if i == 0 { [0.0; 3] } else { [0.0, 0.0, 1.5] };
            world
                .add_particle(Particle {
                    position: [1.0 + 3.0 * i as f64, 5.0, 5.0],
                    radius: 0.5,
                    velocity,
                    spin: [0.0; 3],
                })
                .unwrap();
        }
        assert!(matches!(world.step(), Err(StepError::TooFast { particle: 1, .. })));
    }

    /// 216 spheres of random radii and velocities on a loose lattice, frictional.
    fn lattice_world() -> World<f64, 216, 2048> {
        let mut w = World::new(Params::default(), [6.3, 6.3, 6.3]).unwrap();
        let mut seed = 0x2017_0319_u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for k in 0..216 {
            let (x, y, z) = ((k % 6) as f64, ((k / 6) % 6) as f64, (k / 36) as f64);
            let q = Particle {
                position: [1.05 * x, 1.05 * y, 1.05 * z],
                radius: 0.45 + 0.1 * uniform(),
                velocity: [0.05 * (uniform() - 0.5), 0.05 * (uniform() - 0.5), 0.05 * (uniform() - 0.5)],
                spin: [0.1 * (uniform() - 0.5), 0.0, 0.0],
            };
            w.add_particle(q).unwrap();
        }
        w.set_control(CellControl::isotropic(1e-3, 1e-3)).unwrap();
        w
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let mut base = lattice_world();
        base.set_isa(Isa::Baseline).unwrap();
        base.run(600).unwrap();
        assert!(base.measure().contacts > 100, "the test must exercise contacts");
        for isa in &Isa::ALL[1..] {
            if !isa.available() {
                assert!(base.clone().set_isa(*isa).is_err(), "an unavailable set is refused");
                continue;
            }
            let mut other = lattice_world();
            other.set_isa(*isa).unwrap();
            other.run(600).unwrap();
            assert_eq!(base.checksum(), other.checksum(), "{isa:?}");
            for i in 0..base.len() {
                assert_eq!(
                    base.force(i).unwrap().to_array().map(f64::to_bits),
                    other.force(i).unwrap().to_array().map(f64::to_bits)
                );
                assert_eq!(
                    base.torque(i).unwrap().to_array().map(f64::to_bits),
                    other.torque(i).unwrap().to_array().map(f64::to_bits)
                );
            }
            assert_eq!(base.measure().p.to_bits(), other.measure().p.to_bits());
        }
    }

    #[test]
    fn built_in_place_equals_the_const_empty_stores() {
        extern crate std;
        use std::format;
        // `new_in_place` writes each array element by element: the result must equal the
        // const-constructed empty stores field for field (Debug prints every element), and a
        // world built in place in uninitialised heap memory must step like one built by
        // value (this test also runs under Miri, which checks that nothing uninitialised is
        // read).
        let mut slot = MaybeUninit::<World<f64, 5, 7>>::uninit();
        let w = World::new_in_place(&mut slot, Params::default(), [10.0; 3]).unwrap();
        assert_eq!(format!("{:?}", w.p), format!("{:?}", Particles::<f64, 5>::new()));
        assert_eq!(format!("{:?}", w.nb), format!("{:?}", Neighbours::<f64, 5, 7>::new()));
        let mut a = pair(Params::default(), -0.01);
        let mut slot = MaybeUninit::<World<f64, 2, 4>>::uninit();
        let b = World::new_in_place(&mut slot, Params::default(), [10.0; 3]).unwrap();
        b.add_particle(Particle { position: [4.0, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
        b.add_particle(Particle { position: [4.99, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
        a.run(20).unwrap();
        b.run(20).unwrap();
        assert_eq!(a.checksum(), b.checksum());
        // invalid input: an error, and nothing written
        let mut slot = MaybeUninit::<World<f64, 2, 4>>::uninit();
        let bad = Params { dt: -1.0, ..Params::default() };
        assert!(World::new_in_place(&mut slot, bad, [10.0; 3]).is_err());
    }

    #[test]
    fn stress_of_a_compressed_pair_is_compression_positive() {
        // overlap δ = 0.01 along x: σ_xx = F_n·|d|/V > 0, all other components 0
        let mut w = pair(Params::default(), -0.01);
        w.prepare().unwrap();
        let m = w.measure();
        let es = Material::default().e_star();
        let f_n = 4.0 / 3.0 * es * 0.25f64.sqrt() * 0.01f64.powf(1.5);
        let expect = f_n * 0.99 / 1000.0;
        assert!(((m.stress[0][0] - expect) / expect).abs() < 1e-10, "{} vs {expect}", m.stress[0][0]);
        for (k, row) in m.stress.iter().enumerate() {
            for (l, &s) in row.iter().enumerate() {
                if (k, l) != (0, 0) {
                    assert!(s.abs() < 1e-18, "sigma_{k}{l} = {s}");
                }
            }
        }
        // the force on the left sphere points away from the right one
        assert!(w.force(0).unwrap().x < 0.0 && w.force(1).unwrap().x > 0.0);
        assert_eq!(m.contacts, 1);
        // an isolated frictionless-like pair: ω̃_b² = max(k_n S_n, k_t S_t) exactly
        let mat = Material::default();
        let kn = 2.0 * es * (0.25f64 * 0.01).sqrt();
        let kt = 8.0 * mat.g_star() * (0.25f64 * 0.01).sqrt();
        let (m1, i1) = (crate::sphere_mass(0.5), crate::sphere_inertia(0.5));
        let a2i = 0.495f64 * 0.495 / i1;
        let w2 = (kn * 2.0 / m1).max(kt * (2.0 / m1 + 2.0 * a2i));
        assert!((w.omega_bound() - w2.sqrt()).abs() < 1e-12 * w2.sqrt());
    }

    #[test]
    fn pair_across_the_periodic_boundary() {
        let mut w: World<f64, 2, 4> = World::new(Params::default(), [10.0, 10.0, 10.0]).unwrap();
        w.add_particle(Particle { position: [0.2, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
        w.add_particle(Particle { position: [9.21, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
        w.prepare().unwrap();
        let m = w.measure();
        assert_eq!(m.contacts, 1);
        assert!(m.stress[0][0] > 0.0);
        assert!(w.force(0).unwrap().x > 0.0, "pushed away from its image on the left");
    }

    #[test]
    fn capacity_errors_carry_what_was_refused() {
        let mut w = pair(Params::default(), 0.5);
        let q = Particle { position: [1.0, 1.0, 1.0], radius: 0.5, ..Default::default() };
        match w.add_particle(q) {
            Err(AddError::Full(CapacityError { refused, capacity: 2 })) => assert_eq!(refused, q),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn pair_capacity_refusal_leaves_state_unchanged() {
        // 8 spheres in contact pairs need more than P = 2 slots
        let mut w: World<f64, 8, 2> = World::new(Params::default(), [10.0, 10.0, 10.0]).unwrap();
        for k in 0..8 {
            w.add_particle(Particle { position: [0.9 * k as f64, 5.0, 5.0], radius: 0.5, ..Default::default() })
                .unwrap();
        }
        match w.prepare() {
            Err(StepError::PairCapacity { needed, capacity: 2 }) => assert!(needed >= 7),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_particles_are_refused() {
        let mut w: World<f64, 4, 8> = World::new(Params::default(), [10.0; 3]).unwrap();
        let table = [
            (Particle { radius: 0.0, ..Default::default() }, ConfigError::NonPositive("radius")),
            (Particle { radius: -1.0, ..Default::default() }, ConfigError::NonPositive("radius")),
            (Particle { radius: f64::NAN, ..Default::default() }, ConfigError::NonFinite("radius")),
            (
                Particle { radius: 0.5, position: [f64::INFINITY, 0.0, 0.0], ..Default::default() },
                ConfigError::NonFinite("position"),
            ),
            (
                Particle { radius: 0.5, velocity: [0.0, f64::NAN, 0.0], ..Default::default() },
                ConfigError::NonFinite("velocity"),
            ),
        ];
        for (q, e) in table {
            assert_eq!(w.add_particle(q), Err(AddError::Invalid(e)));
        }
        assert!(w.is_empty());
        assert_eq!(w.step(), Err(StepError::Config(ConfigError::Empty)));
    }

    #[test]
    fn scene_limits_are_checked_before_stepping() {
        let mut w: World<f64, 4, 8> = World::new(Params::default(), [10.0; 3]).unwrap();
        w.add_particle(Particle { position: [1.0; 3], radius: 0.25, ..Default::default() }).unwrap();
        w.add_particle(Particle { position: [5.0; 3], radius: 1.5, ..Default::default() }).unwrap();
        assert!(matches!(w.step(), Err(StepError::Config(ConfigError::SizeRatio { .. }))));
        let mut w: World<f64, 4, 8> = World::new(Params::default(), [2.0, 10.0, 10.0]).unwrap();
        w.add_particle(Particle { position: [1.0; 3], radius: 0.5, ..Default::default() }).unwrap();
        assert!(matches!(w.step(), Err(StepError::Config(ConfigError::CellTooSmall { axis: 0, .. }))));
    }

    #[test]
    fn frictionless_scenes_keep_no_history_and_no_spin() {
        let mut params = Params::default();
        params.material.friction = 0.0;
        let mut w = pair(params, -0.01);
        w.nb.hx[0] = 0.0;
        w.p.wi[0][0] = 0.0;
        // give the pair a shearing velocity: with μ = 0 nothing tangential may appear
        w.p.um[0][1] = 1e-3;
        w.run(10).unwrap();
        assert_eq!((w.nb.hx[0], w.nb.hy[0], w.nb.hz[0]), (0.0, 0.0, 0.0));
        assert_eq!(w.particle(0).unwrap().spin, [0.0; 3]);
        assert_eq!(w.measure().friction_loss, 0.0);
    }

    #[test]
    fn frictional_shear_builds_history_spin_and_equal_opposite_forces() {
        let mut w = pair(Params { damping: Damping::Ratio(0.0), ..Params::default() }, -0.01);
        w.p.um[1][1] = 1e-4;
        w.run(5).unwrap();
        let (f0, f1) = (w.force(0).unwrap(), w.force(1).unwrap());
        assert!((f0 + f1).norm2() < 1e-30, "Newton's third law");
        assert!(f0.y > 0.0, "friction drags sphere 0 along sphere 1's motion");
        let (t0, t1) = (w.torque(0).unwrap(), w.torque(1).unwrap());
        assert!(t0.z > 0.0 && t1.z > 0.0, "both spheres are spun the same way by the shear");
    }

    #[test]
    fn checkpoint_resume_is_bit_identical() {
        let mk = || {
            let mut w: World<f64, 8, 32> = World::new(Params::default(), [5.0; 3]).unwrap();
            for k in 0..8 {
                let (x, y, z) = ((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64);
                let q = Particle {
                    position: [2.4 * x + 0.3, 2.4 * y, 2.4 * z + 0.1],
                    radius: 0.5 + 0.05 * k as f64,
                    velocity: [1e-3 * x, -1e-3 * y, 0.0],
                    ..Default::default()
                };
                w.add_particle(q).unwrap();
            }
            w.set_control(CellControl::isotropic(1e-4, 2e-3)).unwrap();
            w
        };
        let mut a = mk();
        a.run(300).unwrap();
        let mut buf = [0u64; 4096];
        let used = a.save(&mut buf).unwrap();
        assert_eq!(used, a.state_words());
        let mut b = mk();
        b.load(&buf[..used]).unwrap();
        assert_eq!(a.checksum(), b.checksum());
        a.run(300).unwrap();
        b.run(300).unwrap();
        assert_eq!(a.checksum(), b.checksum());
        assert_eq!(a.measure(), b.measure());
        // a truncated or foreign checkpoint is refused
        assert!(mk().load(&buf[..used - 1]).is_err());
        let mut other: World<f32, 8, 32> = World::new(Params::default(), [5.0; 3]).unwrap();
        assert!(other.load(&buf[..used]).is_err());
        let mut small = [0u64; 10];
        assert_eq!(a.save(&mut small), None);
    }

    #[test]
    fn footprint_formula() {
        type W = World<f64, 1000, 8000>;
        let formula = 1000 * W::BYTES_PER_PARTICLE_BASE + 8000 * W::BYTES_PER_PAIR;
        // everything else is a few hundred bytes of scalars
        assert!(W::BYTES >= formula && W::BYTES < formula + 1024, "{} vs {formula}", W::BYTES);
        type F = World<f32, 1000, 8000>;
        let formula = 1000 * F::BYTES_PER_PARTICLE_BASE + 8000 * F::BYTES_PER_PAIR;
        assert!(F::BYTES >= formula && F::BYTES < formula + 1024);
    }
}
