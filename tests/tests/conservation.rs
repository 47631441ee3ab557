//! Conservation and symmetry.

use dimdem_core::{CellControl, Damping, Params, Particle, TimeStep, World};
use dimdem_tests::{loose_packing, SplitMix64};

const N: usize = 200;
type W = World<f64, N, { 10 * N }>;

fn shaken(xi: f64, seed: u64) -> Box<W> {
    let (side, mut parts) = loose_packing(N, 0.5, 0.75, 0.3, seed);
    let mut rng = SplitMix64(seed + 1);
    for p in &mut parts {
        p.velocity = [rng.range(-0.01, 0.01), rng.range(-0.01, 0.01), rng.range(-0.01, 0.01)];
        p.spin = [rng.range(-0.01, 0.01), rng.range(-0.01, 0.01), rng.range(-0.01, 0.01)];
    }
    let mut w = Box::new(
        W::new(
            Params { damping: Damping::Ratio(xi), time_step: TimeStep::Absolute(0.2), ..Params::default() },
            [side * 0.75; 3],
        )
        .unwrap(),
    );
    for p in parts {
        // squeeze the loose packing into a smaller cell: many collisions, no overlap check
        let q = Particle { position: p.position.map(|x| x * 0.75), radius: p.radius, ..p };
        w.add_particle(q).unwrap();
    }
    w.set_control(CellControl::fixed()).unwrap();
    w
}

fn momentum(w: &W) -> ([f64; 3], f64) {
    let (mut p, mut scale) = ([0.0; 3], 0.0);
    for i in 0..w.len() {
        let q = w.particle(i).unwrap();
        let m = dimdem_core::sphere_mass(q.radius);
        for k in 0..3 {
            p[k] += m * q.velocity[k];
            scale += (m * q.velocity[k]).abs();
        }
    }
    (p, scale)
}

#[test]
fn linear_momentum_is_conserved_to_round_off_and_damped_exactly() {
    // No damping: contact forces come in equal and opposite pairs, so Σ m u changes only by
    // the rounding of the force sums: ≤ 1e3·ε·Σ|m u| over 2,000 steps of 200 particles.
    let mut w = shaken(0.0, 3);
    w.prepare().unwrap();
    let (p0, scale) = momentum(&w);
    w.run(2000).unwrap();
    let (p1, _) = momentum(&w);
    assert!(w.measure().contacts > 50, "the test must involve collisions");
    for k in 0..3 {
        assert!((p1[k] - p0[k]).abs() < 1e3 * f64::EPSILON * scale, "axis {k}: {} -> {}", p0[k], p1[k]);
    }
    // Mass-proportional damping takes the same fraction c1 = (1 − α̃Δt̃/2)/(1 + α̃Δt̃/2) of
    // every particle's momentum each step: Σ m u(n) = c1ⁿ·Σ m u(0).
    let mut w = shaken(0.1, 3);
    w.prepare().unwrap();
    let (p0, scale) = momentum(&w);
    let c1 = dimdem_core::Leapfrog::<f64>::new(0.2, w.alpha()).c1;
    w.run(500).unwrap();
    let (p1, _) = momentum(&w);
    for k in 0..3 {
        let expect = p0[k] * c1.powi(500);
        assert!((p1[k] - expect).abs() < 1e3 * f64::EPSILON * scale, "axis {k}: {} vs {expect}", p1[k]);
    }
}

#[test]
fn angular_momentum_of_an_isolated_pair_is_conserved() {
    // An oblique, spinning, sliding impact far from any image: L = Σ (m x × u + I ω) is
    // conserved by the contact law (the torques (R − δ/2)·n × F_t balance the force couple
    // −d × F exactly since |d| = R_i + R_j − δ), and the leapfrog's kick changes m·u and I·ω
    // by exactly those forces and torques times Δt, so L(x(n+1), u(n+½)) is kept to round-off:
    // ≤ 1e-10 relative after ~2,000 steps.
    let run = |dt: f64| {
        let mut w = Box::new(
            World::<f64, 2, 4>::new(
                Params { damping: Damping::Ratio(0.0), time_step: TimeStep::Absolute(dt), ..Params::default() },
                [20.0; 3],
            )
            .unwrap(),
        );
        w.add_particle(Particle {
            position: [5.0, 5.0, 5.0],
            radius: 0.5,
            velocity: [2e-3, 0.0, 0.0],
            spin: [0.0, 0.0, 1e-2],
        })
        .unwrap();
        w.add_particle(Particle {
            position: [6.1, 5.4, 5.1],
            radius: 0.6,
            velocity: [-1e-3, 0.0, 0.0],
            spin: [3e-3, 0.0, 0.0],
        })
        .unwrap();
        let l = |w: &World<f64, 2, 4>| {
            let mut l = [0.0; 3];
            for i in 0..2 {
                let q = w.particle(i).unwrap();
                let (m, inertia) = (dimdem_core::sphere_mass(q.radius), dimdem_core::sphere_inertia(q.radius));
                let (x, u) = (q.position, q.velocity);
                let c = [x[1] * u[2] - x[2] * u[1], x[2] * u[0] - x[0] * u[2], x[0] * u[1] - x[1] * u[0]];
                for k in 0..3 {
                    l[k] += m * c[k] + inertia * q.spin[k];
                }
            }
            l
        };
        w.prepare().unwrap();
        let l0 = l(&w);
        let mut touched = false;
        for _ in 0..(200.0 / dt) as usize {
            w.step().unwrap();
            touched |= w.measure().contacts > 0;
        }
        assert!(touched);
        let l1 = l(&w);
        let norm = l0.iter().map(|x| x * x).sum::<f64>().sqrt();
        ((0..3).map(|k| (l1[k] - l0[k]).powi(2)).sum::<f64>().sqrt() / norm, w.measure().friction_loss)
    };
    let (e1, f1) = run(0.2);
    let (e2, _) = run(0.1);
    eprintln!("relative change of L: {e1:.3e} at dt = 0.2, {e2:.3e} at dt = 0.1 (friction loss {f1:.3e})");
    assert!(f1 > 0.0, "the impact must slide");
    assert!(e1 < 1e-10 && e2 < 1e-10, "L not conserved: {e1}, {e2}");
}

#[test]
fn measures_are_invariant_under_shift_and_renumbering() {
    let (side, parts) = loose_packing(N, 0.5, 0.75, 0.3, 11);
    let build = |ps: &[Particle]| {
        let mut w = Box::new(W::new(Params::default(), [side * 0.8; 3]).unwrap());
        for p in ps {
            let q = Particle { position: p.position.map(|x| x * 0.8), ..*p };
            w.add_particle(q).unwrap();
        }
        w.set_control(CellControl::isotropic(1e-4, 1e-3)).unwrap();
        w.prepare().unwrap();
        w
    };
    let a = build(&parts);
    let shift = [3.3, -7.1, 12.9];
    let shifted: Vec<Particle> = parts
        .iter()
        .map(|p| Particle {
            position: [p.position[0] + shift[0], p.position[1] + shift[1], p.position[2] + shift[2]],
            ..*p
        })
        .collect();
    let mut reversed = parts.clone();
    reversed.reverse();
    let (ma, scale) = (a.measure(), a.measure().p);
    assert!(ma.contacts > 100);
    for (name, other) in [("shifted", build(&shifted)), ("renumbered", build(&reversed))] {
        let m = other.measure();
        assert_eq!(m.contacts, ma.contacts, "{name}");
        // the same sums in another order or from positions rounded differently: a few ulp
        // of the largest term per contact
        for k in 0..3 {
            for l in 0..3 {
                assert!((m.stress[k][l] - ma.stress[k][l]).abs() < 1e-9 * scale, "{name} sigma_{k}{l}");
            }
        }
        assert!((m.ufr - ma.ufr).abs() < 1e-9, "{name} ufr");
        assert_eq!(m.z, ma.z);
    }
}
