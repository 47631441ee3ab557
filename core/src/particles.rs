//! Structure-of-arrays storage of up to `N` spheres.
//!
//! Positions are kept as fractional coordinates s ∈ [0, 1)³ of the periodic cell, so the
//! affine motion of the deforming cell costs nothing and the minimum image is exact; the
//! real position is x = h ⊙ s. Velocities are relative to the affine flow (the "fluctuating"
//! velocity u that mass damping acts on, docs/PHYSICS.md §2).
//!
//! Footprint: 21 numbers of the precision plus 8 bytes per particle (see
//! [`crate::World::BYTES_PER_PARTICLE_BASE`] for the whole world).

use crate::metric::Metric;
use crate::Real;

/// One sphere as given to or read from a world (dimensionless, `f64`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Particle {
    /// centre (L0); any real position, wrapped into the cell
    pub position: [f64; 3],
    /// radius (L0), > 0
    pub radius: f64,
    /// velocity relative to the affine flow (L0/T0)
    pub velocity: [f64; 3],
    /// spin (1/T0)
    pub spin: [f64; 3],
}

/// Mass of a sphere of radius r with ρ̃ = 1: m̃ = 4/3·π·r̃³.
#[inline(always)]
pub fn sphere_mass(r: f64) -> f64 {
    4.0 / 3.0 * core::f64::consts::PI * r * r * r
}

/// Moment of inertia of a solid sphere: Ĩ = 2/5·m̃·r̃².
#[inline(always)]
pub fn sphere_inertia(r: f64) -> f64 {
    0.4 * sphere_mass(r) * r * r
}

/// Slot of the radius in `sr`, of 1/m̃ in `um`, of 1/Ĩ in `wi` and of the stability
/// weight in `ft`.
pub(crate) const LAST: usize = 3;
/// Slot of the torque's first component in `ft`.
pub(crate) const T: usize = 4;
/// Slot of the contact count in `ft`.
pub(crate) const NC: usize = 7;

/// The order in which checkpoints store the components: (group, slot) with the groups
/// 0 `sr`, 1 `um`, 2 `wi`, 3 `ft` — positions, velocities, spins, forces, torques, radii,
/// 1/m̃, 1/Ĩ, weights (the order of the earlier one-array-per-component layout).
pub(crate) const CHECKPOINT_ORDER: [(u8, usize); 19] = [
    (0, 0),
    (0, 1),
    (0, 2),
    (1, 0),
    (1, 1),
    (1, 2),
    (2, 0),
    (2, 1),
    (2, 2),
    (3, 0),
    (3, 1),
    (3, 2),
    (3, T),
    (3, T + 1),
    (3, T + 2),
    (0, LAST),
    (1, LAST),
    (2, LAST),
    (3, LAST),
];

/// The particle arrays: what one contact reads of a particle, and what it adds to it, sits
/// together (one group of 4 or 8 numbers per particle: 32 or 64 bytes at `f64`, aligned so
/// that a group never straddles two cache lines). One array per component would spread a
/// particle over 20 cache lines, and with a capacity of a power of two every array starts on
/// the same cache set, so that the lines of one particle evict each other (measured: 3.7×
/// the L1 misses of a padded layout at N = 4096, ≈ 10 % of the step).
#[derive(Debug, Clone)]
#[repr(C, align(64))]
pub(crate) struct Particles<R, const N: usize> {
    /// f̃ (3), stability weight w_i, t̃ (3), contact count, of the last force evaluation
    /// (the count as a number: exact below 2²⁴ in `f32`)
    pub ft: [[R; 8]; N],
    /// fractional centre s (3), radius r̃
    pub sr: [[R; 4]; N],
    /// velocity relative to the affine flow ũ (3), 1/m̃
    pub um: [[R; 4]; N],
    /// spin ω̃ (3), 1/Ĩ
    pub wi: [[R; 4]; N],
    /// fractional position at the last neighbour rebuild, as three 21-bit fixed-point
    /// numbers in one word ([`REF_BITS`]): it only bounds displacements against the skin,
    /// so ⌊s·2²¹⌋ is enough, with its rounding (< 2⁻²¹ of a side per axis) added to the bound
    pub rf: [u64; N],
    /// the contact dashpots' row V_i of the rigorous bound ([`crate::dashpot`]): scratch of the
    /// force pass, written only when the contacts are damped
    pub wd: [R; N],
    pub n: usize,
}

impl<R: Real, const N: usize> Particles<R, N> {
    #[cfg(test)]
    pub const fn new() -> Self {
        Self {
            ft: [[R::ZERO; 8]; N],
            sr: [[R::ZERO; 4]; N],
            um: [[R::ZERO; 4]; N],
            wi: [[R::ZERO; 4]; N],
            rf: [0; N],
            wd: [R::ZERO; N],
            n: 0,
        }
    }
}

impl<R: Real, const N: usize> Particles<R, N> {
    /// Writes an empty store (all zeros) into `slot` element by element,
    /// without building it on the stack first.
    ///
    /// # Safety
    /// `slot` must be valid for writes and properly aligned. On return every field of
    /// `*slot` is initialised.
    #[allow(unsafe_code)]
    pub unsafe fn init_in_place(slot: *mut Self) {
        // SAFETY (for every write below): `slot` is valid for writes and aligned (the
        // caller's contract); `addr_of_mut!` takes a field's address without reading it or
        // creating a reference to uninitialised memory; an array field's address is valid for
        // writes of that whole array and aligned, which is `in_place::fill`'s contract.
        unsafe {
            use crate::in_place::fill;
            let z = R::ZERO;
            fill(core::ptr::addr_of_mut!((*slot).ft), [z; 8]);
            fill(core::ptr::addr_of_mut!((*slot).sr), [z; 4]);
            fill(core::ptr::addr_of_mut!((*slot).um), [z; 4]);
            fill(core::ptr::addr_of_mut!((*slot).wi), [z; 4]);
            fill(core::ptr::addr_of_mut!((*slot).rf), 0u64);
            fill(core::ptr::addr_of_mut!((*slot).wd), z);
            core::ptr::addr_of_mut!((*slot).n).write(0);
        }
    }

    /// Never called: fails to compile when a field is added and not listed here, so that
    /// [`Self::init_in_place`] cannot silently leave one uninitialised.
    #[allow(dead_code)]
    fn every_field_is_written_by_init_in_place(&self) {
        let Self { ft: _, sr: _, um: _, wi: _, rf: _, wd: _, n: _ } = self;
    }
}

impl<R: Real, const N: usize> Particles<R, N> {
    /// Takes the current positions as the neighbour list's reference.
    #[inline(always)]
    pub fn mark_reference(&mut self) {
        for i in 0..self.n.min(N) {
            self.rf[i] = pack_reference(self.sr[i]);
        }
    }

    /// |h·wrap(s − s_ref)|² (minimum image; the fourth lane of `s` is ignored): the square of
    /// how far particle i at fractional position `s` has moved from its reference, in the
    /// metric of the cell `h` (squared, so that the per-particle work needs no square root;
    /// the largest is rooted once). The
    /// reference is the packed one, so this is within √3·2⁻²¹·max(h) of the true distance
    /// ([`REFERENCE_ERROR`]).
    #[inline(always)]
    pub fn displacement2_from_reference<const G: bool>(&self, i: usize, s: [R; 4], h: &Metric<R, G>) -> R {
        let r = self.rf[i];
        let d = |a: R, shift: u32| {
            // < 2²¹, so exact through i32 (which vectorises where u64 → float does not)
            let q = ((r >> shift) & REF_MASK) as i32;
            crate::metric::wrap(a - R::from_f64(f64::from(q) * REF_STEP))
        };
        h.image([d(s[0], 0), d(s[1], REF_BITS), d(s[2], 2 * REF_BITS)]).norm2()
    }
}

/// Bits per axis of a packed reference position.
pub(crate) const REF_BITS: u32 = 21;
const REF_MASK: u64 = (1 << REF_BITS) - 1;
/// 2⁻²¹: one step of the packed reference.
const REF_STEP: f64 = 1.0 / (1u64 << REF_BITS) as f64;
/// The packed reference is below the position by less than 2⁻²¹ of a side on each axis: the
/// displacement it gives is off by less than √3·2⁻²¹ < 2⁻²⁰ sides.
pub(crate) const REFERENCE_ERROR: f64 = 2.0 * REF_STEP;

/// ⌊s·2²¹⌋ of each axis (s ∈ [0, 1), so each is below 2²¹; anything else saturates into
/// range, which only makes the next rebuild come sooner), x in the low bits.
#[inline(always)]
pub(crate) fn pack_reference<R: Real>(sr: [R; 4]) -> u64 {
    let q = |s: R| ((s.to_f64() * (1u64 << REF_BITS) as f64) as u64).min(REF_MASK);
    q(sr[0]) | (q(sr[1]) << REF_BITS) | (q(sr[2]) << (2 * REF_BITS))
}
