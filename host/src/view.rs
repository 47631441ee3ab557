//! A read-only view of a world without its type parameters.
//!
//! `World<R, N, P, B, PR>` is one type per precision, backend, capacity and rolling flag (24 in
//! the host). What only reads a world — the VTK snapshots, the saved packings, the final state,
//! the progress lines, every [`crate::run::Sink`] — is written once against `&dyn View` and
//! compiled once, not once per kernel configuration. Values come out in f64, in the kernel's
//! dimensionless units (lengths in L0, forces in E·L0², time in T0).

use dimdem_core::{Backend, Cell, ContactForce, Measures, Particle, Real, World};

/// What outputs read of a world.
pub trait View {
    /// particles in the world
    fn len(&self) -> usize;
    /// true when the world holds no particle
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// particle `i` (position wrapped into the cell, velocity fluctuating), `None` past the end
    fn particle(&self, i: usize) -> Option<Particle>;
    /// the fractional position s ∈ [0, 1)³ of particle `i` (0 past the end)
    fn fractional(&self, i: usize) -> [f64; 3];
    /// the contact force on particle `i` at the last force evaluation (0 past the end)
    fn force(&self, i: usize) -> [f64; 3];
    /// the contact torque on particle `i` at the last force evaluation (0 past the end)
    fn torque(&self, i: usize) -> [f64; 3];
    /// the contacts of particle `i` at the last force evaluation (0 past the end)
    fn contacts_of(&self, i: usize) -> usize;
    /// every touching pair, in the kernel's order
    fn for_each_contact(&self, f: &mut dyn FnMut(ContactForce));
    /// the periodic cell
    fn cell(&self) -> &Cell;
    /// t̃ (T0)
    fn time(&self) -> f64;
    /// steps taken
    fn steps(&self) -> u64;
    /// every measure of the present state
    fn measure(&self) -> Measures;
    /// the stress of the last force evaluation: its diagonal and shear parts (E), as
    /// [`World::stress_now`]
    fn stress_now(&self) -> ([f64; 3], [f64; 3]);
    /// the homogenised contact stiffness (Voigt, E), as [`World::contact_stiffness`]
    fn contact_stiffness(&self) -> [[f64; 6]; 6];
}

impl<R: Real, const N: usize, const P: usize, B: Backend<R>, const PR: usize> View for World<R, N, P, B, PR> {
    fn len(&self) -> usize {
        World::len(self)
    }
    fn particle(&self, i: usize) -> Option<Particle> {
        World::particle(self, i)
    }
    fn fractional(&self, i: usize) -> [f64; 3] {
        World::fractional(self, i).map_or([0.0; 3], |v| v.to_array().map(Real::to_f64))
    }
    fn force(&self, i: usize) -> [f64; 3] {
        World::force(self, i).map_or([0.0; 3], |v| v.to_array().map(Real::to_f64))
    }
    fn torque(&self, i: usize) -> [f64; 3] {
        World::torque(self, i).map_or([0.0; 3], |v| v.to_array().map(Real::to_f64))
    }
    fn contacts_of(&self, i: usize) -> usize {
        World::contacts_of(self, i).unwrap_or(0)
    }
    fn for_each_contact(&self, f: &mut dyn FnMut(ContactForce)) {
        World::for_each_contact(self, f);
    }
    fn cell(&self) -> &Cell {
        World::cell(self)
    }
    fn time(&self) -> f64 {
        World::time(self)
    }
    fn steps(&self) -> u64 {
        World::steps(self)
    }
    fn measure(&self) -> Measures {
        World::measure(self)
    }
    fn stress_now(&self) -> ([f64; 3], [f64; 3]) {
        World::stress_now(self)
    }
    fn contact_stiffness(&self) -> [[f64; 6]; 6] {
        World::contact_stiffness(self)
    }
}

/// The spheres of `w` with lengths times `length` and velocities times `velocity` (1 and 1:
/// dimensionless), and its cell: the sides, and the matrix when the cell is not a box.
pub fn packing_of(w: &dyn View, length: f64, velocity: f64) -> crate::packing::Packing {
    let particles = (0..w.len())
        .filter_map(|i| w.particle(i))
        .map(|p| Particle {
            position: p.position.map(|x| x * length),
            radius: p.radius * length,
            velocity: p.velocity.map(|v| v * velocity),
            spin: p.spin,
        })
        .collect();
    let c = w.cell();
    let matrix = (!dimdem_core::mat3::is_diagonal(&c.h)).then(|| c.h.map(|r| r.map(|x| x * length)));
    crate::packing::Packing { cell: Some(c.sides().map(|x| x * length)), matrix, particles }
}
