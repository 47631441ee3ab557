//! # dimdem-core
//!
//! A `no_std`, allocation-free kernel of the discrete element method in the dimensionless form
//! of Yousefi & Ng (2017), *Dimensionless input parameters in discrete element modeling and
//! assessment of scaling techniques*, Computers and Geotechnics 88.
//!
//! Lengths are in units of L0 (default 2·R_min), time in T0 = L0·√(ρ/E), stresses in E, so
//! ρ̃ = Ẽ = 1 ([`Scales`] converts at the door). A [`World`] holds up to `N` spheres and `P`
//! neighbour pairs in fixed arrays, steps them at Δt̃ with a simplified Hertz–Mindlin contact
//! ([`hertz_mindlin`]), global mass damping α̃ = 2·ξ·ω̃_max centred in time ([`Leapfrog`]) and Cundall's local
//! damping α_l ([`local_damping`]),
//! a periodic cell deformed at given strain rates or stresses ([`CellControl`]), and checks
//! every step against the stability bound ([`stability`]): it never panics, every failure is
//! a typed error, and a refused step leaves the state as it was.
//!
//! ## Footprint
//! Memory is fixed by the type: `World::<R, N, P>::BYTES` bytes, about
//! `N·(20·size_of::<R>() + 24) + P·(4 + 3·size_of::<R>())`. With `P = 4·N` (a dense packing
//! needs ≈ 3.5 pairs per sphere with the default skin) that is **296 B per particle at f64**
//! and **168 B per particle at f32**: a 1,000-sphere f32 world takes 164.6 KiB. Rolling
//! resistance ([`rolling`]) needs room for a rolling torque per pair, `World<R, N, P, B, P>`:
//! 3·size_of::<R>() more per pair, 392 B per particle at f64 with `P = 4·N`.
//!
//! ```
//! use dimdem_core::{CellControl, Params, Particle, World};
//! // 8 spheres of radius 0.5 (L0 = their diameter) on a loose lattice
//! let mut w: World<f64, 8, 64> = World::new(Params::default(), [4.0, 4.0, 4.0]).unwrap();
//! for k in 0..8 {
//!     let (x, y, z) = ((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64);
//!     w.add_particle(Particle { position: [2.0 * x + 0.5, 2.0 * y + 0.5, 2.0 * z + 0.5], radius: 0.5, ..Default::default() }).unwrap();
//! }
//! w.set_control(CellControl::isotropic(1e-4, 1e-3)).unwrap();
//! w.run(100).unwrap();
//! let m = w.measure();
//! assert!(m.solid_fraction > 8.0 * 0.5236 / 64.0);
//! ```
#![no_std]
// `unsafe` only where a comment proves it sound: the x86_64 square roots (math.rs), the
// in-place construction (in_place.rs, world/mod.rs) and the AVX2/AVX-512 dispatch (isa.rs,
// world/dispatch.rs).
#![deny(unsafe_code)]
#![deny(missing_docs)]

mod batch;
mod cell;
pub mod checkpoint;
mod control;
pub mod dashpot;
mod error;
pub mod hertz_mindlin;
mod in_place;
mod integrate;
mod isa;
pub mod local_damping;
pub mod mat3;
mod material;
mod math;
mod measure;
mod metric;
mod neighbors;
mod number;
mod observer;
mod params;
mod particles;
mod real;
pub mod rolling;
mod scales;
pub mod stability;
pub mod stiffness;
mod vec3;
mod world;

pub use cell::*;
pub use control::*;
pub use error::*;
pub use integrate::*;
pub use isa::Isa;
pub use local_damping::LocalDamping;
pub use mat3::Mat3;
pub use material::*;
pub use math::{Backend, ExactSqrt, Libm, Micromath};
pub use measure::*;
pub use neighbors::{MAX_NEIGHBOURS, MAX_SIZE_RATIO};
pub use number::Number;
pub use observer::*;
pub use params::*;
pub use particles::{sphere_inertia, sphere_mass, Particle};
pub use real::*;
pub use scales::*;
pub use stability::StabilityPolicy;
pub use vec3::*;
pub use world::*;
