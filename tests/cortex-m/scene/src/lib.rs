//! The scene both sides run: 125 spheres (f32, libm) on a periodic 5×5×5 lattice with random
//! radii and velocities, 300 steps of isotropic compression by the servo and 100 of relaxation
//! at a fixed step, then 200 steps of compression to twice the stress with the adaptive step
//! (these two with Cundall's local damping α_l = 0.3 beside the mass damping), then 160 steps
//! of drained simple shear at a fixed step (γ = 0.8: the cell flips once), all with rolling
//! resistance (μ_r = 0.05) and contact dashpots (e = 0.7).
//! Everything derives from a fixed seed with integer arithmetic, so both sides start from the
//! same bits.
#![no_std]
#![forbid(unsafe_code)]

use dimdem_core::{AxisControl, CellControl, Damping, Libm, Params, Particle, TimeStep, World};

/// Capacities of the scene's world.
pub const N: usize = 125;
/// Pair slots.
pub const P: usize = 4 * N;
/// The world type (with room for the rolling histories).
pub type SceneWorld = World<f32, N, P, Libm, P>;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1) with 53 bits: an exact integer-to-float conversion.
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// What a run reports: the state digest and the steps taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outcome {
    /// [`World::checksum`] of the final state
    pub checksum: u64,
    /// steps taken
    pub steps: u64,
    /// bits of the final mean stress (f64), to print alongside
    pub p_bits: u64,
    /// flips of the cell (the scene shears past one)
    pub flips: u64,
}

/// Builds the scene in `w` and runs it.
pub fn run(w: &mut SceneWorld) -> Result<Outcome, dimdem_core::StepError> {
    let mut rng = Rng(20_170_319);
    let spacing = 1.45;
    for k in 0..N {
        let (x, y, z) = ((k % 5) as f64, ((k / 5) % 5) as f64, (k / 25) as f64);
        let r = 0.5 + 0.15 * rng.uniform();
        let v = [0.02 * (rng.uniform() - 0.5), 0.02 * (rng.uniform() - 0.5), 0.02 * (rng.uniform() - 0.5)];
        let q = Particle { position: [x * spacing, y * spacing, z * spacing], radius: r, velocity: v, spin: [0.0; 3] };
        if w.add_particle(q).is_err() {
            return Err(dimdem_core::StepError::Config(dimdem_core::ConfigError::Empty));
        }
    }
    w.set_control(CellControl::isotropic(1e-4, 2e-3))?;
    w.run(300)?;
    w.set_control(CellControl::fixed())?;
    w.set_local_damping(0.3)?;
    w.run(100)?;
    w.set_time_step(TimeStep::Adaptive { safety: 0.8 })?;
    w.set_control(CellControl::isotropic(2e-4, 2e-3))?;
    w.run(200)?;
    w.set_local_damping(0.0)?;
    // v_x = γ̇·y, σ_yy held: γ = 0.005 a step for 160 steps
    w.set_time_step(TimeStep::Absolute(0.3))?;
    // the shear with the spins undamped (the paper's damping), after compression with them damped
    w.set_damping(Damping::Ratio(0.1), false)?;
    let normal = AxisControl::Stress { target: 2e-4, max_rate: 2e-3 };
    w.reset_strain_reference();
    w.set_control(CellControl::simple_shear(0, 1, 0.005 / 0.3, normal))?;
    w.run(160)?;
    let m = w.measure();
    Ok(Outcome { checksum: w.checksum(), steps: w.steps(), p_bits: m.p.to_bits(), flips: m.flips })
}

/// A fresh world for the scene.
pub fn world() -> Result<SceneWorld, dimdem_core::ConfigError> {
    let mut params = Params {
        damping: Damping::Ratio(0.1),
        damp_rotations: true,
        time_step: TimeStep::Absolute(0.3),
        ..Params::default()
    };
    params.material.rolling_friction = 0.05;
    params.material.restitution = 0.7;
    World::new(params, [5.0 * 1.45; 3])
}
