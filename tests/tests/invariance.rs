//! The paper's central claim (docs/PHYSICS.md §1): with the same dimensionless inputs the response in
//! the dimensionless scale is the same whatever ρ, E and L0. Checked against an independent
//! SI-unit integrator (tests/src/si_reference.rs), not by running the kernel twice.

use dimdem_core::{Damping, KgPerM3, Meters, Params, Particle, Pascals, Scales, Seconds, TimeStep, World};
use dimdem_tests::prop::runner;
use dimdem_tests::si_reference::Reference;
use proptest::prelude::*;

/// A handful of spheres in a small cell, in units of L0: positions, velocities, spins, radii.
type Spheres = Vec<([f64; 3], [f64; 3], [f64; 3], f64)>;

fn cluster() -> impl Strategy<Value = Spheres> {
    prop::collection::vec(
        (
            [0.0f64..3.0, 0.0f64..3.0, 0.0f64..3.0],
            [-0.01f64..0.01, -0.01f64..0.01, -0.01f64..0.01],
            [-0.01f64..0.01, -0.01f64..0.01, -0.01f64..0.01],
            0.45f64..0.55,
        ),
        2..=6,
    )
}

#[test]
fn dimensionless_kernel_matches_an_si_integrator_for_any_rho_e_l0() {
    // (ρ, E, L0) log-uniform over 10³ kg/m³·[0.1, 100], 10⁹ Pa·[1e-3, 1e3], [1e-6, 1] m
    let scales = (-1.0f64..2.0, -3.0f64..3.0, -6.0f64..0.0);
    let params = (0.0f64..0.6, 0.0f64..0.3, 0.1f64..0.5, any::<bool>()); // μ, ξ, Δt/Δt_c, spins damped
    let (with_contacts, compared) = (core::cell::Cell::new(0u32), core::cell::Cell::new(0u32));
    runner(48)
        .run(&(cluster(), scales, params), |(spheres, (lr, le, ll), (mu, xi, frac, damp_rotations))| {
            let (rho, e, l0) = (1e3 * 10f64.powf(lr), 1e9 * 10f64.powf(le), 10f64.powf(ll));
            let sc = Scales::new(KgPerM3(rho), Pascals(e), Meters(l0)).unwrap();
            let side = 3.2;
            // dimensionless kernel
            let r_min = spheres.iter().map(|s| s.3).fold(f64::INFINITY, f64::min);
            let dt = frac * dimdem_core::dt_crit_paper_tilde(r_min);
            let mut p = Params {
                damping: Damping::Ratio(xi),
                damp_rotations,
                time_step: TimeStep::Absolute(dt),
                ..Params::default()
            };
            p.material.friction = mu;
            let mut w = Box::new(World::<f64, 8, 64>::new(p, [side; 3]).unwrap());
            for &(x, v, s, r) in &spheres {
                if w.add_particle(Particle { position: x, velocity: v, spin: s, radius: r }).is_err() {
                    return Ok(());
                }
            }
            if w.prepare().is_err() {
                return Ok(());
            }
            // the same scene in SI, built from the kernel's own starting bits
            let si: Vec<_> = (0..w.len())
                .map(|i| {
                    let q = w.particle(i).unwrap();
                    (
                        q.position.map(|x| sc.length_si(x).0),
                        q.velocity.map(|v| sc.velocity_si(v).0),
                        q.spin.map(|s| sc.rate_si(s).0),
                        sc.length_si(q.radius).0,
                    )
                })
                .collect();
            let dt_si: Seconds = sc.time_si(dt);
            let mut reference =
                Reference::new(&si, [sc.length_si(side).0; 3], rho, e, p.material.poisson, mu, xi, dt_si.0);
            reference.damp_rotations = damp_rotations;
            // short runs: chaotic separation of the two round-off histories stays far below 1e-9
            let mut touched = false;
            for _ in 0..200 {
                if w.step().is_err() {
                    return Ok(());
                }
                reference.step();
                touched |= w.measure().contacts > 0;
            }
            compared.set(compared.get() + 1);
            with_contacts.set(with_contacts.get() + u32::from(touched));
            let vscale = sc.velocity_si(0.01).0;
            for i in 0..w.len() {
                let (q, b) = (w.particle(i).unwrap(), reference.bodies[i]);
                for k in 0..3 {
                    let mut dx = sc.length_si(q.position[k]).0 - b.x[k];
                    let cell = sc.length_si(side).0;
                    dx -= cell * (dx / cell).round();
                    prop_assert!(
                        dx.abs() <= 1e-9 * cell,
                        "position {i}.{k}: {dx:e} of cell {cell:e} (rho={rho:e}, E={e:e}, L0={l0:e})"
                    );
                    let dv = sc.velocity_si(q.velocity[k]).0 - b.v[k];
                    prop_assert!(dv.abs() <= 1e-9 * vscale, "velocity {i}.{k}: {dv:e} of {vscale:e}");
                    let dw = sc.rate_si(q.spin[k]).0 - b.w[k];
                    prop_assert!(dw.abs() <= 1e-9 * sc.rate_si(0.02).0, "spin {i}.{k}: {dw:e}");
                }
            }
            Ok(())
        })
        .unwrap();
    eprintln!("{} cases compared, {} with contacts", compared.get(), with_contacts.get());
    assert!(compared.get() >= 24 && with_contacts.get() >= compared.get() / 2, "the property must exercise contacts");
}
