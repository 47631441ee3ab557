//! Table tests of the world beside its code.

use super::*;
use crate::{Damping, Material, Params, Particle, StepError, TimeStep};

fn pair(params: Params, gap: f64) -> World<f64, 2, 4> {
    let mut w = World::new(params, [10.0, 10.0, 10.0]).unwrap();
    w.add_particle(Particle { position: [4.0, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
    w.add_particle(Particle { position: [5.0 + gap, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
    w
}

#[test]
fn the_dry_run_names_the_first_particle_that_moves_too_far() {
    // (particle, velocity, spin) -> which refusal; the others are at rest, apart
    let params = Params { time_step: TimeStep::Absolute(0.5), damping: Damping::Ratio(0.0), ..Params::default() };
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
pub(super) fn lattice_world_with(params: Params) -> World<f64, 216, 2048> {
    lattice_world_rolling(params)
}

/// [`lattice_world_with`] with room for `PR` rolling histories.
pub(super) fn lattice_world_rolling<const PR: usize>(params: Params) -> World<f64, 216, 2048, Libm, PR> {
    let mut w = World::new(params, [6.3, 6.3, 6.3]).unwrap();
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
    let adaptive = Params { time_step: TimeStep::Adaptive { safety: 0.8 }, ..Params::default() };
    for params in [Params::default(), adaptive] {
        same_bits_on_every_instruction_set::<0>(params);
    }
    // local damping: its factors on every force and torque component, in every lane
    same_bits_on_every_instruction_set::<0>(Params { local_damping: 0.3, ..Params::default() });
    // contact dashpots: their lanes, the damping rows and the bound from them
    let mut dashpots = Params::default();
    dashpots.material.restitution = 0.3;
    same_bits_on_every_instruction_set::<0>(dashpots);
    // rolling resistance: its lanes, torques and histories
    let mut rolling = Params::default();
    rolling.material.rolling_friction = 0.1;
    same_bits_on_every_instruction_set::<2048>(rolling);
}

fn same_bits_on_every_instruction_set<const PR: usize>(params: Params) {
    let mut base = lattice_world_rolling::<PR>(params);
    base.set_isa(Isa::Baseline).unwrap();
    base.run(600).unwrap();
    assert!(base.measure().contacts > 100, "the test must exercise contacts");
    for isa in &Isa::ALL[1..] {
        if !isa.available() {
            assert!(base.clone().set_isa(*isa).is_err(), "an unavailable set is refused");
            extern crate std;
            std::eprintln!("SKIPPED {isa:?}: this machine lacks it, its step was not compared");
            continue;
        }
        let mut other = lattice_world_rolling::<PR>(params);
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
        assert_eq!(base.dt().to_bits(), other.dt().to_bits());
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
    assert_eq!(format!("{:?}", w.nb), format!("{:?}", Neighbours::<f64, 5, 7, 0>::new()));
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
    let bad = Params { time_step: TimeStep::Absolute(-1.0), ..Params::default() };
    assert!(World::new_in_place(&mut slot, bad, [10.0; 3]).is_err());
}

#[test]
fn built_in_place_steps_as_one_built_by_value() {
    // a world built in its caller's memory (the host's runs and step-by-step cells keep it
    // there, through the reference returned): the same world as one built by value, step for
    // step (also under Miri: nothing uninitialised is read through the reference)
    let mut a = pair(Params::default(), -0.01);
    let mut slot = MaybeUninit::<World<f64, 2, 4>>::uninit();
    let b = World::new_in_place_with_cell(&mut slot, Params::default(), Cell::new([10.0; 3]).unwrap()).unwrap();
    b.add_particle(Particle { position: [4.0, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
    b.add_particle(Particle { position: [4.99, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
    a.run(20).unwrap();
    b.run(20).unwrap();
    assert_eq!(a.checksum(), b.checksum());
    let bad = Params { time_step: TimeStep::Absolute(-1.0), ..Params::default() };
    let mut slot = MaybeUninit::<World<f64, 2, 4>>::uninit();
    assert!(World::new_in_place_with_cell(&mut slot, bad, Cell::new([10.0; 3]).unwrap()).is_err());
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
    // an isolated pair of equal spheres: ω̃_b² = 2·max(k_n/m, k_t·(1/m + a²/I))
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
        w.add_particle(Particle { position: [0.9 * k as f64, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
    }
    let before = w.checksum();
    match w.prepare() {
        Err(StepError::PairCapacity { needed, capacity: 2 }) => assert!(needed >= 7),
        other => panic!("{other:?}"),
    }
    assert_eq!(w.checksum(), before, "a refused preparation leaves the state as it was");
    assert_eq!(w.steps(), 0);
    // and so does a refused step: the same refusal, the same bits
    assert!(matches!(w.step(), Err(StepError::PairCapacity { .. })));
    assert_eq!(w.checksum(), before);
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
    // R_max/R_min = 21 > MAX_SIZE_RATIO = 20
    let mut w: World<f64, 4, 8> = World::new(Params::default(), [10.0; 3]).unwrap();
    w.add_particle(Particle { position: [1.0; 3], radius: 0.05, ..Default::default() }).unwrap();
    w.add_particle(Particle { position: [5.0; 3], radius: 1.05, ..Default::default() }).unwrap();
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
    checkpoint_resume_with(Params::default(), 300);
    // in the middle of an adaptive run (its longer steps compress this small cell sooner):
    // the step, the last step and the schedule come back
    checkpoint_resume_with(Params { time_step: TimeStep::Adaptive { safety: 0.7 }, ..Params::default() }, 20);
    // the local damping comes back with the state (a world built without it resumes with it)
    checkpoint_resume_with(Params { local_damping: 0.25, ..Params::default() }, 300);
    // and so does the restitution of the dashpots
    let mut dashpots = Params::default();
    dashpots.material.restitution = 0.4;
    checkpoint_resume_with(dashpots, 300);
}

fn checkpoint_resume_with(params: Params, steps: u64) {
    let mk = || {
        let mut w: World<f64, 8, 32> = World::new(params, [5.0; 3]).unwrap();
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
    a.run(steps).unwrap();
    let mut buf = [0u64; 4096];
    let used = a.save(&mut buf).unwrap();
    assert_eq!(used, a.state_words());
    let mut b = mk();
    b.load(&buf[..used]).unwrap();
    assert_eq!(a.checksum(), b.checksum());
    assert_eq!((a.dt().to_bits(), a.dt_prev().to_bits()), (b.dt().to_bits(), b.dt_prev().to_bits()));
    a.run(steps).unwrap();
    b.run(steps).unwrap();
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
    // everything else is scalars and the cell's four 3×3 matrices: about a kilobyte
    assert!(W::BYTES >= formula && W::BYTES < formula + 2048, "{} vs {formula}", W::BYTES);
    type F = World<f32, 1000, 8000>;
    let formula = 1000 * F::BYTES_PER_PARTICLE_BASE + 8000 * F::BYTES_PER_PAIR;
    assert!(F::BYTES >= formula && F::BYTES < formula + 2048);
}

#[test]
fn damp_rotations_decides_whether_a_spin_decays() {
    // (damp_rotations, ξ): a frictional pair in contact, sphere 0 spinning about y, and a free
    // sphere far away spinning about z. The free spin decays as c1ⁿ, c1 = (1 − α̃Δt̃/2)/(1 + α̃Δt̃/2),
    // when the spins are damped, and keeps its bits when they are not (nor with ξ = 0); the
    // pair's spin is drained by the contact either way, faster when damped.
    let steps = 200u64;
    let mut pair_spin = [0.0f64; 2];
    for (case, (rot, xi)) in [(false, 0.1), (true, 0.1), (true, 0.0)].into_iter().enumerate() {
        let params = Params {
            damping: Damping::Ratio(xi),
            damp_rotations: rot,
            time_step: TimeStep::Absolute(0.2),
            ..Params::default()
        };
        let mut w = World::<f64, 3, 8>::new(params, [10.0; 3]).unwrap();
        let spin0 = [0.0, 1e-3, 0.0];
        w.add_particle(Particle { position: [4.0, 5.0, 5.0], radius: 0.5, spin: spin0, ..Default::default() }).unwrap();
        w.add_particle(Particle { position: [4.99, 5.0, 5.0], radius: 0.5, ..Default::default() }).unwrap();
        let free0 = [0.0, 0.0, 2e-3];
        w.add_particle(Particle { position: [8.0, 8.0, 8.0], radius: 0.5, spin: free0, ..Default::default() }).unwrap();
        w.run(steps).unwrap();
        let free = w.particle(2).unwrap().spin;
        let alpha_dt = w.alpha() * 0.2;
        if rot && xi > 0.0 {
            let c1 = (1.0 - alpha_dt / 2.0) / (1.0 + alpha_dt / 2.0);
            let expect = free0[2] * c1.powi(steps as i32);
            assert!((free[2] - expect).abs() < 1e-12 * free0[2], "case {case}: {} vs {expect}", free[2]);
            assert!(free[2] < 0.99 * free0[2]);
        } else {
            assert_eq!(free, free0, "case {case}: an undamped free spin keeps its bits");
        }
        let spin = w.particle(0).unwrap().spin[1];
        assert!(spin.abs() < spin0[1], "case {case}: the contact drains the spin");
        if xi > 0.0 {
            pair_spin[usize::from(rot)] = spin.abs();
        }
    }
    assert!(pair_spin[1] < pair_spin[0], "damped spins decay faster: {pair_spin:?}");
}

#[test]
fn set_damping_changes_alpha_from_the_next_step_and_is_validated() {
    let mut w = pair(Params::default(), 1.0);
    w.prepare().unwrap();
    let a = w.alpha();
    w.set_damping(Damping::Ratio(0.05), true).unwrap();
    assert_eq!(w.alpha(), 0.5 * a, "α̃ = 2ξ/R̃_min");
    assert_eq!((w.alpha_spin(), w.params().damp_rotations), (w.alpha(), true));
    w.set_damping(Damping::Ratio(0.05), false).unwrap();
    assert_eq!(w.alpha_spin(), 0.0);
    let before = *w.params();
    assert!(w.set_damping(Damping::Ratio(-1.0), true).is_err());
    assert!(w.set_damping(Damping::Ratio(f64::NAN), true).is_err());
    assert_eq!(*w.params(), before, "a refused change keeps the old damping");
}

#[test]
fn rolling_resistance_needs_room_for_its_history() {
    let mut params = Params::default();
    params.material.rolling_friction = 0.1;
    assert_eq!(
        World::<f64, 8, 64>::new(params, [4.0; 3]).err(),
        Some(ConfigError::RollingHistory { capacity: 0, needed: 64 })
    );
    assert!(World::<f64, 8, 64, Libm, 64>::new(params, [4.0; 3]).is_ok());
    // the alias is that type, backend defaulted
    let w: World<f64, 8, 64, Libm, 64> = crate::RollingWorld::<f64, 8, 64>::new(params, [4.0; 3]).unwrap();
    assert_eq!(w.params().material.rolling_friction, 0.1);
    assert_eq!(crate::RollingWorld::<f64, 8, 64>::BYTES, World::<f64, 8, 64, Libm, 64>::BYTES);
    // room for it and no rolling friction: nothing computed, the same bits as without the room
    let mut a = lattice_world_rolling::<0>(Params::default());
    let mut b = lattice_world_rolling::<2048>(Params::default());
    a.run(300).unwrap();
    b.run(300).unwrap();
    assert_eq!(a.checksum(), b.checksum());
    assert_eq!(World::<f64, 216, 2048, Libm, 2048>::BYTES - World::<f64, 216, 2048>::BYTES, 2048 * 3 * 8);
}

#[test]
fn local_damping_is_validated_changes_from_the_next_step_and_scales_the_bound() {
    let mut w = pair(Params { damping: Damping::Ratio(0.0), ..Params::default() }, -0.02);
    w.prepare().unwrap();
    let contacts = w.omega_bound();
    assert!(contacts > 0.0);
    let before = *w.params();
    for bad in [-0.1, 1.0, 1.5, f64::NAN, f64::INFINITY] {
        assert!(w.set_local_damping(bad).is_err(), "α_l = {bad}");
        assert_eq!(*w.params(), before, "a refused change keeps the old local damping");
    }
    let mut undamped = w.clone();
    w.set_local_damping(0.44).unwrap();
    // ω̃_b·√(1 + α_l), the contacts' own bound kept apart
    assert_eq!(w.omega_bound(), contacts * crate::math::sqrt64(1.44));
    assert_eq!(w.omega_bound_contacts(), contacts);
    assert_eq!(w.dt_crit_rigorous(), 2.0 / (contacts * crate::math::sqrt64(1.44)));
    // the pair pushes apart: the force follows the motion after the first step, so local damping
    // takes (1 − α_l) of it and the spheres separate more slowly than undamped ones
    w.run(20).unwrap();
    undamped.run(20).unwrap();
    let speed = |w: &World<f64, 2, 4>| w.particle(1).unwrap().velocity[0];
    assert!(speed(&w) > 0.0 && speed(&w) < speed(&undamped), "{} vs {}", speed(&w), speed(&undamped));
    assert!(w.measure().damping_loss > 0.0, "the local damping's work is booked");
}

#[test]
fn a_step_between_the_damped_and_the_contacts_bound_is_refused_and_nothing_changes() {
    let params = Params { policy: StabilityPolicy::Rigorous, local_damping: 0.5, ..Params::default() };
    let mut w = pair(params, -0.02);
    w.prepare().unwrap();
    // stable for the contacts alone, not with the damping's stiffening by up to 1.5
    let dt = 0.95 * 2.0 / w.omega_bound_contacts();
    assert!(dt > w.dt_crit_rigorous());
    w.set_time_step(TimeStep::Absolute(dt)).unwrap();
    let before = w.checksum();
    assert!(matches!(w.step(), Err(StepError::Unstable { .. })));
    assert_eq!(w.checksum(), before);
    w.set_time_step(TimeStep::Absolute(0.99 * w.dt_crit_rigorous())).unwrap();
    w.step().unwrap();
}

#[test]
fn a_flow_faster_than_a_particle_may_move_is_refused_even_at_a_tiny_step() {
    // (component, rate, Δt̃, refused): the cell is 10 long, so |rate| ≤ MAX_SPEED/10 = 10⁵,
    // whatever the strain per step (here ≤ 2·10⁻⁷, far below MAX_STRAIN_PER_STEP)
    let cases = [
        ("strain_rate", 0.9e5, 1e-12, false),
        ("strain_rate", 2e5, 1e-12, true),
        ("shear_rate", -2e5, 1e-12, true),
        ("spin", 2e5, 1e-12, true),
        // the step fuzzer's find: at a denormal step such a rate strains by nothing, but the
        // dashpots' forces from the flow's velocity overflowed the measures
        ("shear_rate", -1.4e245, 3.2e-319, true),
    ];
    let params = Params { material: Material { restitution: 0.4, ..Material::default() }, ..Params::default() };
    for (name, r, dt, refused) in cases {
        let mut w = pair(params, -0.02);
        let mut ctl = CellControl::fixed();
        match name {
            "strain_rate" => ctl.axes[2] = AxisControl::Rate(r),
            "shear_rate" => ctl.shear[2] = AxisControl::Rate(r),
            _ => ctl.spin[0] = r,
        }
        w.set_control(ctl).unwrap();
        w.set_time_step(TimeStep::Absolute(dt)).unwrap();
        w.prepare().unwrap();
        let before = w.checksum();
        match (w.step(), refused) {
            (Ok(()), false) => {
                let m = w.measure();
                assert!(m.ufr.is_finite() && m.p.is_finite() && m.damping_loss.is_finite(), "{name} {r}: {m:?}");
            }
            (Err(StepError::Config(ConfigError::OutOfRange { name: got, max, .. })), true) => {
                assert_eq!(got, name);
                assert!(max <= MAX_SPEED / 10.0 && r.abs() > max, "{name} {r}: limit {max}");
                assert_eq!(w.checksum(), before, "a refused step changed the state");
            }
            (res, _) => panic!("{name} {r} at Δt̃ {dt}: {res:?}, expected refused = {refused}"),
        }
    }
}

#[test]
fn set_restitution_is_validated_and_the_next_step_sees_the_new_dashpots() {
    // a frictionless pair closing head-on in a cell of side 8 (positions round-trip exactly)
    let params = Params { time_step: TimeStep::Absolute(0.02), damping: Damping::Ratio(0.0), ..Params::default() };
    let build = |e: f64, parts: &[Particle]| {
        let mut p = params;
        p.material.restitution = e;
        let mut w = World::<f64, 2, 4>::new(p, [8.0; 3]).unwrap();
        for q in parts {
            w.add_particle(*q).unwrap();
        }
        w.prepare().unwrap();
        w
    };
    let start = [
        Particle { position: [3.5, 4.0, 4.0], radius: 0.5, velocity: [0.01, 0.0, 0.0], ..Default::default() },
        Particle { position: [4.49, 4.0, 4.0], radius: 0.5, velocity: [-0.01, 0.0, 0.0], ..Default::default() },
    ];
    let mut a = build(1.0, &start);
    a.run(20).unwrap();
    // refused: out of (0, 1] or not finite; nothing changes
    let before = (a.checksum(), a.omega_bound().to_bits());
    for bad in [0.0, -0.5, 1.5, f64::NAN] {
        assert!(a.set_restitution(bad).is_err(), "{bad}");
        assert_eq!((a.checksum(), a.omega_bound().to_bits()), before, "{bad}");
    }
    // the same value again is no change at all
    a.set_restitution(1.0).unwrap();
    assert_eq!(a.checksum(), before.0);
    // dashpots from now on: the same as a world built with them at this state
    let undamped_bound = a.omega_bound();
    a.set_restitution(0.2).unwrap();
    let now: [Particle; 2] = core::array::from_fn(|i| a.particle(i).unwrap());
    let mut b = build(0.2, &now);
    a.prepare().unwrap();
    assert_eq!(a.omega_bound().to_bits(), b.omega_bound().to_bits());
    assert!(a.omega_bound() > undamped_bound, "the dashpots raise the bound's frequency");
    a.run(10).unwrap();
    b.run(10).unwrap();
    for i in 0..2 {
        let (p, q) = (a.particle(i).unwrap(), b.particle(i).unwrap());
        assert_eq!(p.position.map(f64::to_bits), q.position.map(f64::to_bits), "particle {i}");
        assert_eq!(p.velocity.map(f64::to_bits), q.velocity.map(f64::to_bits), "particle {i}");
    }
    assert!(a.measure().damping_loss > 0.0, "the dashpots dissipate");
}
