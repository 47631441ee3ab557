//! The kernel's "done when": a random loose packing of 1,000 spheres compressed isotropically
//! by the servo to σ̃0 = 1e-4, then sheared in drained triaxial compression, all through the
//! core's API.

use dimdem_core::{CellControl, Damping, EventCounts, Params, TimeStep, World};
use dimdem_tests::loose_packing;

const N: usize = 1000;
const P: usize = 8 * N;

#[test]
fn isotropic_then_triaxial_1000_spheres() {
    // radii uniform in [R_min, 1.5 R_min] with R_min = 0.5 (L0 = 2 R_min), ν = 0.3, μ = 0.5
    let (side, parts) = loose_packing(N, 0.5, 0.75, 0.3, 42);
    let params = Params { damping: Damping::Ratio(0.1), time_step: TimeStep::Absolute(0.3), ..Params::default() };
    let mut w: Box<World<f64, N, P>> = Box::new(World::new(params, [side; 3]).unwrap());
    for q in parts {
        w.add_particle(q).unwrap();
    }
    let sigma0 = 1e-4;
    let mut events = EventCounts::default();
    w.set_control(CellControl::isotropic(sigma0, 1e-3)).unwrap();
    let mut at_rest = None;
    for _ in 0..200_000 {
        w.step_with(&mut events).unwrap();
        if w.steps() % 100 == 0 {
            let m = w.measure();
            let on_target = (0..3).all(|a| (m.stress[a][a] - sigma0).abs() < 0.01 * sigma0);
            if on_target && m.ufr < 0.01 {
                at_rest = Some(m);
                break;
            }
        }
    }
    let m = at_rest.expect("isotropic stage did not reach sigma0 within 1 % with UFR < 1 %");
    eprintln!(
        "isotropic: {} steps, p = {:.5e}, UFR = {:.4}, Z = {:.3}, phi = {:.4}",
        m.step, m.p, m.ufr, m.z, m.solid_fraction
    );
    assert_eq!(events.servo_converged, 3, "each servo reports its convergence once");
    assert!(events.rebuilds > 0);
    // a stressed random packing of frictional spheres: mechanically stable, Z_mech ≥ 4
    // (isostatic limit for μ → ∞), solid fraction between random loose and random close
    assert!(m.z_mech >= 4.0 && m.solid_fraction > 0.53 && m.solid_fraction < 0.65, "{m:?}");

    // drained triaxial at ε̇̃ = 1e-5: inertial number I = ε̇̃·d̃/√p̃ ≈ 1.25e-3 (quasi-static)
    w.reset_strain_reference();
    w.set_control(CellControl::triaxial(1e-5, sigma0, 1e-3)).unwrap();
    let (mut peak, mut worst_lateral, mut worst_ufr) = (0.0f64, 0.0f64, 0.0f64);
    loop {
        w.step().unwrap();
        if w.steps() % 50 != 0 {
            continue;
        }
        let m = w.measure();
        peak = peak.max(m.q_over_p);
        if m.eps_a > 0.005 {
            for a in 0..2 {
                worst_lateral = worst_lateral.max((m.stress[a][a] - sigma0).abs() / sigma0);
            }
            worst_ufr = worst_ufr.max(m.ufr);
        }
        if m.eps_a >= 0.10 {
            break;
        }
    }
    let m = w.measure();
    eprintln!(
        "triaxial to eps_a = {:.3}: peak q/p = {peak:.3}, final q/p = {:.3}, eps_v = {:.4}, worst lateral error {:.4}, worst UFR {:.4}",
        m.eps_a, m.q_over_p, m.eps_v, worst_lateral, worst_ufr
    );
    // the lateral servo holds σ̃0 while the axial side is driven
    assert!(worst_lateral < 0.02, "lateral stress drifted by {worst_lateral}");
    // stress ratio of μ = 0.5 spheres: macroscopic friction angle 15°–35°,
    // q/p = 6 sin φ/(3 − sin φ) ∈ [0.57, 1.42]
    assert!(peak > 0.57 && peak < 1.42, "peak q/p = {peak}");
    assert!(worst_ufr < 0.1, "shear not quasi-static: UFR reached {worst_ufr}");
}
