//! Basic promises of the kernel seen from outside: determinism, precision agreement, the
//! energy balance, refusal of unstable steps with the state unchanged.

use dimdem_core::{
    AxisControl, Bound, CellControl, Damping, Libm, Micromath, Params, StabilityPolicy, StepError, TimeStep, World,
};
use dimdem_tests::loose_packing;

const N: usize = 200;
const P: usize = 10 * N;

fn world<R: dimdem_core::Real, B: dimdem_core::Backend<R>>(params: Params) -> Box<World<R, N, P, B>> {
    world_with(params)
}

/// [`world`] with room for `PR` rolling histories (0 or `P`).
fn world_with<R: dimdem_core::Real, B: dimdem_core::Backend<R>, const PR: usize>(
    params: Params,
) -> Box<World<R, N, P, B, PR>> {
    let (side, parts) = loose_packing(N, 0.5, 0.75, 0.3, 7);
    let mut w = Box::new(World::new(params, [side; 3]).unwrap());
    for q in parts {
        w.add_particle(q).unwrap();
    }
    w.set_control(CellControl::isotropic(1e-4, 1e-3)).unwrap();
    w
}

#[test]
fn identical_inputs_give_identical_bits() {
    let mut a = world::<f64, Libm>(Params::default());
    let mut b = world::<f64, Libm>(Params::default());
    a.run(3000).unwrap();
    b.run(3000).unwrap();
    assert_eq!(a.checksum(), b.checksum());
    assert_eq!(a.measure(), b.measure());
}

/// Boundary work = Δkinetic + Δelastic + damping + friction + Mindlin term, over 600 T0 of
/// isotropic compression from a loose state followed by 300 T0 of drained triaxial shear. The closure error is the integration error:
/// it must shrink as Δt̃ is halved (second order without friction; first order with it,
/// because the tangential spring is evaluated at the end of the step), so each halving must
/// cut it by at least 1.6 (first order, 2, less 20 % for the chaotic trajectory).
#[test]
fn energy_balance_closes_as_dt_shrinks() {
    // (μ, ξ, the spins damped too): the damping loss books Ĩ|ω̄|² only when they are
    for (mu, xi, rot) in [(0.0, 0.0, false), (0.5, 0.1, false), (0.5, 0.1, true)] {
        let mut errs = [0.0f64; 3];
        for (k, dt) in [0.1, 0.05, 0.025].into_iter().enumerate() {
            let step = |w: &mut Box<World<f64, N, P, Libm>>, t: f64| w.run((t / dt) as u64).unwrap();
            let (err, work) = closure_error(TimeStep::Absolute(dt), (mu, xi, rot, 0.0), TRIAXIAL, step);
            errs[k] = err;
            eprintln!("mu={mu} xi={xi} damp_rotations={rot} dt={dt}: closure error {err:.3e} of the work {work:.4e}");
        }
        assert!(errs[0] / errs[1] > 1.6 && errs[1] / errs[2] > 1.6, "mu={mu}: {errs:?}");
    }
}

/// The same balance with an adaptive step: the variable-step leapfrog books damping over the
/// kick interval and the boundary work and tangential increments over the actual step, so the
/// closure error still shrinks as the safety (and so every step) is halved.
#[test]
fn energy_balance_closes_with_an_adaptive_step() {
    for (mu, xi) in [(0.0, 0.0), (0.5, 0.1)] {
        let mut errs = [0.0f64; 3];
        for (k, safety) in [0.4, 0.2, 0.1].into_iter().enumerate() {
            let until = |w: &mut Box<World<f64, N, P, Libm>>, t: f64| {
                let t1 = w.time();
                while w.time() < t1 + t {
                    w.step().unwrap();
                }
            };
            let (err, _) = closure_error(TimeStep::Adaptive { safety }, (mu, xi, false, 0.0), TRIAXIAL, until);
            errs[k] = err;
            eprintln!("mu={mu} xi={xi} safety={safety}: closure error {err:.3e}");
        }
        assert!(errs[0] / errs[1] > 1.6 && errs[1] / errs[2] > 1.6, "mu={mu}: {errs:?}");
    }
}

/// The same balance in drained simple shear on the general cell (v_x = γ̇·y at γ̇ = 2e-4, σ_yy
/// held): the boundary work V·Σ σ_ij·ε̇_ij·Δt̃ takes the shear components, the spin turns the
/// velocities, spins and tangential forces with the cell without changing their energy.
#[test]
fn energy_balance_closes_in_simple_shear() {
    let shear = CellControl::simple_shear(0, 1, 2e-4, AxisControl::Stress { target: 1e-4, max_rate: 1e-3 });
    for (mu, xi) in [(0.0, 0.0), (0.5, 0.1)] {
        let mut errs = [0.0f64; 3];
        for (k, dt) in [0.1, 0.05, 0.025].into_iter().enumerate() {
            let step = |w: &mut Box<World<f64, N, P, Libm>>, t: f64| w.run((t / dt) as u64).unwrap();
            let (err, work) = closure_error(TimeStep::Absolute(dt), (mu, xi, false, 0.0), shear, step);
            errs[k] = err;
            eprintln!("simple shear mu={mu} xi={xi} dt={dt}: closure error {err:.3e} of the work {work:.4e}");
        }
        assert!(errs[0] / errs[1] > 1.6 && errs[1] / errs[2] > 1.6, "mu={mu}: {errs:?}");
    }
}

/// The same balance with rolling resistance (μ_r = 0.1 and 0.3, spins damped or not): the
/// rolling spring's energy is in `elastic`, its work at the cap in `rolling_loss`, the change of
/// k_r with the overlap in the Mindlin term. First order, as the tangential spring. (Undamped,
/// the frictional compression is a sequence of impacts whose closure error converges
/// irregularly, with or without rolling resistance; like the other frictional balances this one
/// is damped.)
#[test]
fn energy_balance_closes_with_rolling_resistance() {
    for (mu_r, xi, rot) in [(0.1, 0.1, false), (0.3, 0.1, false), (0.1, 0.1, true)] {
        let mut errs = [0.0f64; 3];
        let mut rolled = 0.0f64;
        for (k, dt) in [0.1, 0.05, 0.025].into_iter().enumerate() {
            let step = |w: &mut Box<World<f64, N, P, Libm, P>>, t: f64| {
                w.run((t / dt) as u64).unwrap();
                rolled = rolled.max(w.measure().rolling_loss);
            };
            let (err, work) = closure_error(TimeStep::Absolute(dt), (0.5, xi, rot, mu_r), TRIAXIAL, step);
            errs[k] = err;
            eprintln!(
                "mu_r={mu_r} xi={xi} damp_rotations={rot} dt={dt}: closure error {err:.3e} of the work {work:.4e}"
            );
        }
        // rolling at the cap happened, so the balance tested its loss
        assert!(rolled > 0.0, "mu_r={mu_r}: no rolling at the cap");
        assert!(errs[0] / errs[1] > 1.6 && errs[1] / errs[2] > 1.6, "mu_r={mu_r}: {errs:?}");
    }
}

/// The second stage of the balance tests: drained triaxial shear.
const TRIAXIAL: CellControl = CellControl::triaxial(1e-4, 1e-4, 1e-3);

/// The relative closure error |work − Δkinetic − Δelastic − losses|/|work| (and the work) of
/// 600 T0 of isotropic compression then 300 T0 under `second` (a shear), `advance` stepping
/// the world through a duration; `(mu, xi, damp_rotations, mu_r)` the friction, the damping
/// and the rolling friction.
fn closure_error<const PR: usize>(
    time_step: TimeStep,
    (mu, xi, damp_rotations, mu_r): (f64, f64, bool, f64),
    second: CellControl,
    mut advance: impl FnMut(&mut Box<World<f64, N, P, Libm, PR>>, f64),
) -> (f64, f64) {
    let mut params = Params { damping: Damping::Ratio(xi), damp_rotations, time_step, ..Params::default() };
    params.material.friction = mu;
    params.material.rolling_friction = mu_r;
    let mut w = world_with::<f64, Libm, PR>(params);
    w.prepare().unwrap();
    let m0 = w.measure();
    advance(&mut w, 600.0);
    w.set_control(second).unwrap();
    advance(&mut w, 300.0);
    let m = w.measure();
    let stored = (m.kinetic - m0.kinetic) + (m.elastic - m0.elastic);
    let lost = m.damping_loss + m.friction_loss + m.mindlin_loss + m.rolling_loss;
    ((m.boundary_work - stored - lost).abs() / m.boundary_work.abs(), m.boundary_work)
}

#[test]
fn f32_follows_f64_over_a_short_run() {
    let mut a = world::<f64, Libm>(Params::default());
    let mut b = world::<f32, Libm>(Params::default());
    let mut c = world::<f32, Micromath>(Params::default());
    a.run(4000).unwrap();
    b.run(4000).unwrap();
    c.run(4000).unwrap();
    let (ma, mb, mc) = (a.measure(), b.measure(), c.measure());
    eprintln!("p: f64 {:.6e} f32 {:.6e} micromath {:.6e}", ma.p, mb.p, mc.p);
    eprintln!("phi: f64 {:.6} f32 {:.6} micromath {:.6}", ma.solid_fraction, mb.solid_fraction, mc.solid_fraction);
    // Particle trajectories are chaotic and separate from the first rounding difference;
    // what must agree are the servo-held stress and the solid fraction, sample means over
    // ~400 contacts whose spread between realisations is a few per cent at most.
    for (m, name) in [(mb, "f32"), (mc, "micromath")] {
        assert!((m.p - ma.p).abs() < 0.02 * ma.p, "{name}: p {} vs {}", m.p, ma.p);
        assert!((m.solid_fraction - ma.solid_fraction).abs() < 1e-3, "{name}: phi");
    }
}

#[test]
fn a_step_above_the_paper_bound_is_refused_and_nothing_changes() {
    let mut w = world::<f64, Libm>(Params { time_step: TimeStep::Absolute(1.2), ..Params::default() });
    w.prepare().unwrap();
    let before = w.checksum();
    match w.step() {
        Err(StepError::Unstable { dt, dt_crit, bound: Bound::Paper }) => {
            assert_eq!(dt, 1.2);
            assert_eq!(dt_crit, w.dt_crit_paper());
            assert_eq!(dt_crit, 2.0 * w.r_min());
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(w.checksum(), before);
    w.set_policy(StabilityPolicy::Rigorous);
    // no contacts yet in the loose packing: the rigorous bound allows it
    assert!(w.step().is_ok());
}
