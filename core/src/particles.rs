//! Structure-of-arrays storage of up to `N` spheres.
//!
//! Positions are kept as fractional coordinates s ∈ [0, 1)³ of the periodic cell, so the
//! affine motion of the deforming cell costs nothing and the minimum image is exact; the
//! real position is x = h ⊙ s. Velocities are relative to the affine flow (the "fluctuating"
//! velocity u that mass damping acts on, PHYSICS §2).
//!
//! Footprint: 19 numbers of the precision plus 14 bytes per particle (see
//! [`crate::World::BYTES_PER_PARTICLE_BASE`] for the whole world).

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

/// The particle arrays.
#[derive(Debug, Clone)]
pub(crate) struct Particles<R, const N: usize> {
    pub n: usize,
    pub sx: [R; N],
    pub sy: [R; N],
    pub sz: [R; N],
    pub ux: [R; N],
    pub uy: [R; N],
    pub uz: [R; N],
    pub wx: [R; N],
    pub wy: [R; N],
    pub wz: [R; N],
    pub fx: [R; N],
    pub fy: [R; N],
    pub fz: [R; N],
    pub tx: [R; N],
    pub ty: [R; N],
    pub tz: [R; N],
    pub rad: [R; N],
    pub inv_m: [R; N],
    pub inv_i: [R; N],
    /// fractional positions at the last neighbour rebuild (f32 is enough: they only bound
    /// displacements against the skin, with the rounding added to the bound)
    pub rx: [f32; N],
    pub ry: [f32; N],
    pub rz: [f32; N],
    /// stability weight w_i of the last force evaluation
    pub wb: [R; N],
    /// contacts of the last force evaluation
    pub nc: [u16; N],
}

impl<R: Real, const N: usize> Particles<R, N> {
    #[cfg(test)]
    pub const fn new() -> Self {
        Self {
            n: 0,
            sx: [R::ZERO; N],
            sy: [R::ZERO; N],
            sz: [R::ZERO; N],
            ux: [R::ZERO; N],
            uy: [R::ZERO; N],
            uz: [R::ZERO; N],
            wx: [R::ZERO; N],
            wy: [R::ZERO; N],
            wz: [R::ZERO; N],
            fx: [R::ZERO; N],
            fy: [R::ZERO; N],
            fz: [R::ZERO; N],
            tx: [R::ZERO; N],
            ty: [R::ZERO; N],
            tz: [R::ZERO; N],
            rad: [R::ZERO; N],
            inv_m: [R::ZERO; N],
            inv_i: [R::ZERO; N],
            rx: [0.0; N],
            ry: [0.0; N],
            rz: [0.0; N],
            wb: [R::ZERO; N],
            nc: [0; N],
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
            core::ptr::addr_of_mut!((*slot).n).write(0);
            fill(core::ptr::addr_of_mut!((*slot).sx), z);
            fill(core::ptr::addr_of_mut!((*slot).sy), z);
            fill(core::ptr::addr_of_mut!((*slot).sz), z);
            fill(core::ptr::addr_of_mut!((*slot).ux), z);
            fill(core::ptr::addr_of_mut!((*slot).uy), z);
            fill(core::ptr::addr_of_mut!((*slot).uz), z);
            fill(core::ptr::addr_of_mut!((*slot).wx), z);
            fill(core::ptr::addr_of_mut!((*slot).wy), z);
            fill(core::ptr::addr_of_mut!((*slot).wz), z);
            fill(core::ptr::addr_of_mut!((*slot).fx), z);
            fill(core::ptr::addr_of_mut!((*slot).fy), z);
            fill(core::ptr::addr_of_mut!((*slot).fz), z);
            fill(core::ptr::addr_of_mut!((*slot).tx), z);
            fill(core::ptr::addr_of_mut!((*slot).ty), z);
            fill(core::ptr::addr_of_mut!((*slot).tz), z);
            fill(core::ptr::addr_of_mut!((*slot).rad), z);
            fill(core::ptr::addr_of_mut!((*slot).inv_m), z);
            fill(core::ptr::addr_of_mut!((*slot).inv_i), z);
            fill(core::ptr::addr_of_mut!((*slot).rx), 0.0f32);
            fill(core::ptr::addr_of_mut!((*slot).ry), 0.0f32);
            fill(core::ptr::addr_of_mut!((*slot).rz), 0.0f32);
            fill(core::ptr::addr_of_mut!((*slot).wb), z);
            fill(core::ptr::addr_of_mut!((*slot).nc), 0u16);
        }
    }

    /// Never called: fails to compile when a field is added and not listed here, so that
    /// [`Self::init_in_place`] cannot silently leave one uninitialised.
    #[allow(dead_code)]
    fn every_field_is_written_by_init_in_place(&self) {
        let Self {
            n: _,
            sx: _,
            sy: _,
            sz: _,
            ux: _,
            uy: _,
            uz: _,
            wx: _,
            wy: _,
            wz: _,
            fx: _,
            fy: _,
            fz: _,
            tx: _,
            ty: _,
            tz: _,
            rad: _,
            inv_m: _,
            inv_i: _,
            rx: _,
            ry: _,
            rz: _,
            wb: _,
            nc: _,
        } = self;
    }
}

impl<R: Real, const N: usize> Particles<R, N> {
    /// Takes the current positions as the neighbour list's reference.
    pub fn mark_reference(&mut self) {
        for i in 0..self.n {
            self.rx[i] = self.sx[i].to_f64() as f32;
            self.ry[i] = self.sy[i].to_f64() as f32;
            self.rz[i] = self.sz[i].to_f64() as f32;
        }
    }

    /// |h ⊙ (s − s_ref)|² (minimum image): the square of how far particle i at fractional
    /// position `s` has moved from its reference, in the metric of the cell `h` (squared, so
    /// that the per-particle work needs no square root; the largest is rooted once).
    #[inline(always)]
    pub fn displacement2_from_reference(&self, i: usize, s: [R; 3], h: [R; 3]) -> R {
        let d = |a: R, r: f32, hk: R| crate::neighbors::wrap(a - R::from_f64(f64::from(r))) * hk;
        let (x, y, z) = (d(s[0], self.rx[i], h[0]), d(s[1], self.ry[i], h[1]), d(s[2], self.rz[i], h[2]));
        x * x + y * y + z * z
    }
}
