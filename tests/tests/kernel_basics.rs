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
/// isotropic compression from a loose state followed by 300 T0 of drained triaxial shear. The
/// closure error is the integration error: it must shrink as Δt̃ is halved. With friction the
/// scheme is first order (the tangential spring is evaluated at the end of the step), so each
/// halving must cut it by at least 1.6 (first order's 2, less 20 % for the chaotic
/// trajectory). Without friction it is second order: over the two halvings the error must
/// fall by at least 8 (an order of 1.5, which first order cannot reach; second order gives
/// 16), each halving by more than 2. At every step the balance closes to 0.1 % of the work.
#[test]
fn energy_balance_closes_as_dt_shrinks() {
    // (μ, ξ, the spins damped too): the damping loss books Ĩ|ω̄|² only when they are
    for (mu, xi, rot) in [(0.0, 0.0, false), (0.5, 0.1, false), (0.5, 0.1, true)] {
        let mut errs = [0.0f64; 3];
        for (k, dt) in [0.1, 0.05, 0.025].into_iter().enumerate() {
            let step = |w: &mut Box<World<f64, N, P, Libm>>, t: f64| w.run((t / dt) as u64).unwrap();
            let (err, work) =
                closure_error(TimeStep::Absolute(dt), Knobs { mu, xi, damp_rotations: rot, ..NONE }, TRIAXIAL, step);
            errs[k] = err;
            eprintln!("mu={mu} xi={xi} damp_rotations={rot} dt={dt}: closure error {err:.3e} of the work {work:.4e}");
        }
        converges(errs, mu == 0.0, 1e-3, &format!("mu={mu}"));
    }
}

/// The closure errors of three halvings of the step, `errs`, fall as the scheme's order says
/// (see [`energy_balance_closes_as_dt_shrinks`]): by at least 8 over the two halvings and more
/// than 2 each when `second_order`, by at least 1.6 each otherwise; and every one is below
/// `ceiling` (relative to the work).
fn converges(errs: [f64; 3], second_order: bool, ceiling: f64, what: &str) {
    assert!(errs.iter().all(|&e| e < ceiling), "{what}: closure errors {errs:?} above {ceiling} of the work");
    let (r1, r2) = (errs[0] / errs[1], errs[1] / errs[2]);
    if second_order {
        assert!(r1 * r2 > 8.0 && r1 > 2.0 && r2 > 2.0, "{what}: not second order, {errs:?}");
    } else {
        assert!(r1 > 1.6 && r2 > 1.6, "{what}: not first order, {errs:?}");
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
            // (a budget of 100·t/safety steps: an adaptive step of at least 0.01·safety, a
            // hundredth of what it takes here, or the test fails instead of hanging)
            let until = |w: &mut Box<World<f64, N, P, Libm>>, t: f64| {
                let t1 = w.time();
                dimdem_tests::stats::until((100.0 * t / safety) as u64, "the adaptive run's duration", || {
                    w.step().unwrap();
                    w.time() >= t1 + t
                });
            };
            let (err, _) = closure_error(TimeStep::Adaptive { safety }, Knobs { mu, xi, ..NONE }, TRIAXIAL, until);
            errs[k] = err;
            eprintln!("mu={mu} xi={xi} safety={safety}: closure error {err:.3e}");
        }
        // the adaptive step at safety 0.4 steps at up to 0.8 of the bound: 1 % of the work
        converges(errs, mu == 0.0, 1e-2, &format!("adaptive mu={mu}"));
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
            let (err, work) = closure_error(TimeStep::Absolute(dt), Knobs { mu, xi, ..NONE }, shear, step);
            errs[k] = err;
            eprintln!("simple shear mu={mu} xi={xi} dt={dt}: closure error {err:.3e} of the work {work:.4e}");
        }
        converges(errs, mu == 0.0, 1e-3, &format!("simple shear mu={mu}"));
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
            let (err, work) = closure_error(
                TimeStep::Absolute(dt),
                Knobs { mu: 0.5, xi, damp_rotations: rot, mu_r, ..NONE },
                TRIAXIAL,
                step,
            );
            errs[k] = err;
            eprintln!(
                "mu_r={mu_r} xi={xi} damp_rotations={rot} dt={dt}: closure error {err:.3e} of the work {work:.4e}"
            );
        }
        // rolling at the cap happened, so the balance tested its loss
        assert!(rolled > 0.0, "mu_r={mu_r}: no rolling at the cap");
        converges(errs, false, 1e-3, &format!("mu_r={mu_r}"));
    }
}

/// The same balance with Cundall's local damping and with contact dashpots, table-driven.
/// Local damping (α_l = 0.2 alone, frictionless and frictional; 0.1 beside mass damping): its
/// forces act over the kick with the step's mean velocity, so their work is booked exactly and
/// the closure error is the integrator's, of the same order as without it (second order when
/// frictionless), within 0.1 % of the work. Dashpots (e = 0.5 and 0.2, frictionless and
/// frictional, no mass damping; beside local damping): their work is booked from the
/// velocities of the step before the force evaluation, a first-order estimate
/// ([`dimdem_core::dashpot`]), so the error must fall at least as first order does, within 1 %.
/// In every case the damping takes a sizeable part of the work, so its booking is tested.
#[test]
fn energy_balance_closes_with_local_damping_and_dashpots() {
    let local = |mu, xi, local| Knobs { mu, xi, local, ..NONE };
    let dashpots = |mu, restitution, local| Knobs { mu, restitution, local, ..NONE };
    // (knobs, second order, ceiling on the closure error relative to the work)
    let cases = [
        (local(0.0, 0.0, 0.2), true, 1e-3),
        (local(0.5, 0.0, 0.2), false, 1e-3),
        (local(0.5, 0.1, 0.1), false, 1e-3),
        (dashpots(0.0, 0.5, 0.0), false, 1e-2),
        (dashpots(0.5, 0.5, 0.0), false, 1e-2),
        (dashpots(0.5, 0.2, 0.1), false, 1e-2),
    ];
    for (k, second_order, ceiling) in cases {
        let mut errs = [0.0f64; 3];
        let mut lost = 0.0f64;
        for (i, dt) in [0.1, 0.05, 0.025].into_iter().enumerate() {
            let step = |w: &mut Box<World<f64, N, P, Libm>>, t: f64| {
                w.run((t / dt) as u64).unwrap();
                lost = w.measure().damping_loss;
            };
            let (err, work) = closure_error(TimeStep::Absolute(dt), k, TRIAXIAL, step);
            errs[i] = err;
            eprintln!("{k:?} dt={dt}: closure error {err:.3e} of the work {work:.4e}, damping {lost:.4e}");
            assert!(lost > 0.05 * work.abs(), "{k:?}: damping loss {lost} of the work {work}");
        }
        converges(errs, second_order, ceiling, &format!("{k:?}"));
    }
}

/// The second stage of the balance tests: drained triaxial shear.
const TRIAXIAL: CellControl = CellControl::triaxial(1e-4, 1e-4, 1e-3);

/// The damping and friction of a balance test: friction μ, mass damping ξ (of the spins too
/// with `damp_rotations`), rolling friction μ_r, local damping α_l, the dashpots' restitution e
/// (1: none).
#[derive(Debug, Clone, Copy)]
struct Knobs {
    mu: f64,
    xi: f64,
    damp_rotations: bool,
    mu_r: f64,
    local: f64,
    restitution: f64,
}

/// Frictionless, undamped, no rolling resistance, no dashpots.
const NONE: Knobs = Knobs { mu: 0.0, xi: 0.0, damp_rotations: false, mu_r: 0.0, local: 0.0, restitution: 1.0 };

/// The relative closure error |work − Δkinetic − Δelastic − losses|/|work| (and the work) of
/// 600 T0 of isotropic compression then 300 T0 under `second` (a shear), `advance` stepping
/// the world through a duration, with the friction and damping `k`.
fn closure_error<const PR: usize>(
    time_step: TimeStep,
    k: Knobs,
    second: CellControl,
    mut advance: impl FnMut(&mut Box<World<f64, N, P, Libm, PR>>, f64),
) -> (f64, f64) {
    let mut params = Params {
        damping: Damping::Ratio(k.xi),
        damp_rotations: k.damp_rotations,
        time_step,
        local_damping: k.local,
        ..Params::default()
    };
    params.material.friction = k.mu;
    params.material.rolling_friction = k.mu_r;
    params.material.restitution = k.restitution;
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
    // 4,000 steps of the isotropic compression, before the trajectory is chaotic, compared on
    // what the servo does not hold (it holds p): the solid fraction φ, the elastic energy and
    // the coordination Z. f32 rounds once per operation: accumulated linearly over the steps,
    // 4,000·2⁻²⁴ = 2.4e-4 relative bounds its drift from f64. Micromath's square root is off
    // by up to 6.1 % (`math.rs`), so are its Hertz forces: the elastic energy inherits that
    // to first order, and at the held stress the overlaps (under 1 % of a diameter at
    // σ̃ = 1e-4) shift by 2/3 of it, φ by 3·(2/3)·6.1 %·1e-2 = 1.2e-3 relative. Z may differ
    // by a contact or two at the threshold of touching (2/N each).
    let steps = 4000;
    let mut a = world::<f64, Libm>(Params::default());
    let mut b = world::<f32, Libm>(Params::default());
    let mut c = world::<f32, Micromath>(Params::default());
    a.run(steps).unwrap();
    b.run(steps).unwrap();
    c.run(steps).unwrap();
    let (ma, mb, mc) = (a.measure(), b.measure(), c.measure());
    let f32_drift = steps as f64 * 2f64.powi(-24);
    for (m, name, phi_tol, energy_tol) in [(mb, "f32", f32_drift, f32_drift), (mc, "micromath", 1.2e-3, 0.061)] {
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
        eprintln!(
            "{name}: phi {:.3e}, elastic energy {:.3e} relative to f64; Z {} against {}",
            rel(m.solid_fraction, ma.solid_fraction),
            rel(m.elastic, ma.elastic),
            m.z,
            ma.z
        );
        assert!(
            rel(m.solid_fraction, ma.solid_fraction) < phi_tol,
            "{name}: phi {} vs {}",
            m.solid_fraction,
            ma.solid_fraction
        );
        assert!(rel(m.elastic, ma.elastic) < energy_tol, "{name}: elastic {} vs {}", m.elastic, ma.elastic);
        assert!((m.z - ma.z).abs() <= 2.0 * 2.0 / N as f64 + 1e-12, "{name}: Z {} vs {}", m.z, ma.z);
        assert!(ma.z > 3.0, "the compression must have made contacts");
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
