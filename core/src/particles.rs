//! Structure-of-arrays storage of up to `N` spheres.
//!
//! Positions are kept as fractional coordinates s ∈ [0, 1)³ of the periodic cell, so the
//! affine motion of the deforming cell costs nothing and the minimum image is exact; the
//! real position is x = h ⊙ s. Velocities are relative to the affine flow (the "fluctuating"
//! velocity u that mass damping acts on, PHYSICS §2).
//!
//! Footprint: 20 numbers of the precision plus 2 bytes per particle (see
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
    /// L1 displacement since the last neighbour rebuild (L0)
    pub disp: [R; N],
    /// stability weight w_i of the last force evaluation
    pub wb: [R; N],
    /// contacts of the last force evaluation
    pub nc: [u16; N],
}

impl<R: Real, const N: usize> Particles<R, N> {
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
            disp: [R::ZERO; N],
            wb: [R::ZERO; N],
            nc: [0; N],
        }
    }
}
