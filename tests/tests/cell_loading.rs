//! Loading paths of the general cell on the default packing (1,000 spheres, radii uniform in
//! [R_min, 1.5 R_min], μ = 0.5, compressed isotropically to σ̃0 = 1e-4 with UFR < 1 %): the
//! element test (drained triaxial compression, the kernel's "done when"), drained simple shear,
//! undrained cyclic simple shear, constant p, true triaxial, extension, and the shear servo.
//! The packing is compressed once and shared (each test takes a clone). Every loop has a step
//! budget ([`until`]): a wrong sign fails instead of running forever.

use std::sync::OnceLock;

use dimdem::sweep::ensemble::stat;
use dimdem_core::{AxisControl, CellControl, Damping, EventCounts, Measures, Params, TimeStep, World};
use dimdem_tests::loose_packing;
use dimdem_tests::stats::{slope_se, until};

const N: usize = 1000;
const P: usize = 8 * N;
type W = World<f64, N, P>;
const SIGMA0: f64 = 1e-4;
/// The element test's peak q/p over the packings of seeds 1–16, mean and standard deviation of
/// one packing (`bench/element_test_ensemble.sh`: scenes/paper_style.toml, the same protocol).
const PEAK_MEAN: f64 = 0.7488;
const PEAK_SD: f64 = 0.0360;
/// The steady τ/σ_n of drained simple shear (mean over γ ≥ 0.8) over the packings of seeds
/// 1–16, mean and standard deviation of one packing (`bench/simple_shear_ensemble.sh`: the
/// same protocol from scenes/paper_style.toml's isotropic stage).
const STEADY_MEAN: f64 = 0.4591;
const STEADY_SD: f64 = 0.0079;

/// The default packing compressed by the servo to σ̃0 within 1 % on every axis with UFR < 1 %
/// (checked every 100 steps), with the events of the compression and its last measures.
struct Compressed {
    world: Box<W>,
    events: EventCounts,
    at_rest: Measures,
}

fn compressed() -> &'static Compressed {
    static ONCE: OnceLock<Compressed> = OnceLock::new();
    ONCE.get_or_init(|| {
        // radii uniform in [R_min, 1.5 R_min] with R_min = 0.5 (L0 = 2 R_min), ν = 0.3, μ = 0.5
        let (side, parts) = loose_packing(N, 0.5, 0.75, 0.3, 42);
        let params = Params { damping: Damping::Ratio(0.1), time_step: TimeStep::Absolute(0.3), ..Params::default() };
        let mut w: Box<W> = Box::new(World::new(params, [side; 3]).unwrap());
        for q in parts {
            w.add_particle(q).unwrap();
        }
        w.set_control(CellControl::isotropic(SIGMA0, 1e-3)).unwrap();
        let mut events = EventCounts::default();
        until(200_000, "the isotropic stage (σ̃0 within 1 %, UFR < 1 %)", || {
            w.step_with(&mut events).unwrap();
            if w.steps() % 100 != 0 {
                return false;
            }
            let m = w.measure();
            (0..3).all(|a| (m.stress[a][a] - SIGMA0).abs() < 0.01 * SIGMA0) && m.ufr < 0.01
        });
        let at_rest = w.measure();
        w.reset_strain_reference();
        Compressed { world: w, events, at_rest }
    })
}

/// A clone of the compressed packing.
fn sample() -> Box<W> {
    compressed().world.clone()
}

/// τ = −σ_xy (symmetric part): positive when it resists v_x = γ̇·y.
fn tau(m: &dimdem_core::Measures) -> f64 {
    -0.5 * (m.stress[0][1] + m.stress[1][0])
}

#[test]
fn isotropic_then_triaxial_1000_spheres() {
    // The kernel's "done when": the isotropic stage of the shared packing, then drained
    // triaxial compression at ε̇̃ = 1e-5 (inertial number I = ε̇̃·d̃/√p̃ ≈ 1.25e-3, quasi-static).
    let c = compressed();
    let m = &c.at_rest;
    eprintln!(
        "isotropic: {} steps, p = {:.5e}, UFR = {:.4}, Z = {:.3}, phi = {:.4}",
        m.step, m.p, m.ufr, m.z, m.solid_fraction
    );
    assert_eq!(c.events.servo_converged, 3, "each servo reports its convergence once");
    assert!(c.events.rebuilds > 0);
    // a stressed random packing of frictional spheres: mechanically stable, Z_mech ≥ 4
    // (isostatic limit for μ → ∞), solid fraction between random loose and random close
    assert!(m.z_mech >= 4.0 && m.solid_fraction > 0.53 && m.solid_fraction < 0.65, "{m:?}");

    let mut w = sample();
    w.set_control(CellControl::triaxial(1e-5, SIGMA0, 1e-3)).unwrap();
    let (mut peak, mut worst_lateral, mut worst_ufr) = (0.0f64, 0.0f64, 0.0f64);
    // ε_a = 0.10 at 3e-6 per step: 33,333 steps
    until(50_000, "triaxial to ε_a = 0.10", || {
        w.step().unwrap();
        if w.steps() % 50 != 0 {
            return false;
        }
        let m = w.measure();
        peak = peak.max(m.q_over_p);
        if m.eps_a > 0.005 {
            for a in 0..2 {
                worst_lateral = worst_lateral.max((m.stress[a][a] - SIGMA0).abs() / SIGMA0);
            }
            worst_ufr = worst_ufr.max(m.ufr);
        }
        m.eps_a >= 0.10
    });
    let m = w.measure();
    eprintln!(
        "triaxial to eps_a = {:.3}: peak q/p = {peak:.3}, final q/p = {:.3}, eps_v = {:.4}, worst lateral error {:.4}, worst UFR {:.4}",
        m.eps_a, m.q_over_p, m.eps_v, worst_lateral, worst_ufr
    );
    // the lateral servo holds σ̃0 while the axial side is driven
    assert!(worst_lateral < 0.02, "lateral stress drifted by {worst_lateral}");
    // The peak of this one packing (seed 42) against the ensemble of the same protocol on
    // packings 1–16 ([`PEAK_MEAN`] ± [`PEAK_SD`]): within 4 standard deviations of one packing
    // and of the ensemble mean's own error (±0.15, a 1-in-15,000 event for a normal spread,
    // where the window of friction angles 15–35° it replaces was ±0.43).
    let band = 4.0 * (PEAK_SD * PEAK_SD * (1.0 + 1.0 / 16.0)).sqrt();
    assert!((peak - PEAK_MEAN).abs() < band, "peak q/p = {peak}, ensemble {PEAK_MEAN} ± {PEAK_SD}");
    assert!(worst_ufr < 0.1, "shear not quasi-static: UFR reached {worst_ufr}");
}

#[test]
fn drained_simple_shear_reaches_a_steady_stress_ratio() {
    // v_x = γ̇·y at γ̇ = 1e-4 (inertial number 1e-2) with σ_yy held at σ̃0, to γ = 2.4 (three
    // flips of the cell). Past γ ≈ 0.7 the packing is at its critical state: τ/σ_n fluctuates
    // about a constant, with a correlation of Δγ ≈ 0.3 (measured in blocks of 0.1). From
    // γ = 0.8 the samples are grouped in eight blocks of Δγ = 0.2; the least-squares slope of
    // the block means against γ is steady if it is within 3 standard errors of zero and if even
    // its 2-SE bound changes τ/σ_n by less than 20 % over the window (Δγ = 1.6): a drift the
    // test could not see would fail the second condition (one SE of the slope is about 4.5 %
    // of τ/σ_n over the window with eight blocks of correlated samples).
    let mut w = sample();
    let rate = 1e-4;
    w.set_control(CellControl::simple_shear(0, 1, rate, AxisControl::Stress { target: SIGMA0, max_rate: 1e-3 }))
        .unwrap();
    let mut blocks = vec![Vec::new(); 8];
    let mut worst_normal = 0.0f64;
    // γ = 2.4 at γ̇·Δt̃ = 3e-5 per step is 80,000 steps
    until(120_000, "simple shear to γ = 2.4", || {
        w.step().unwrap();
        if w.steps() % 100 != 0 {
            return false;
        }
        let g = w.cell().shear_strain()[2];
        let m = w.measure();
        let ratio = tau(&m) / m.stress[1][1];
        if g > 0.05 {
            worst_normal = worst_normal.max((m.stress[1][1] - SIGMA0).abs() / SIGMA0);
        }
        if g >= 0.8 {
            let k = (((g - 0.8) / 0.2) as usize).min(7);
            blocks[k].push(ratio);
        }
        g >= 2.4
    });
    let means: Vec<f64> = blocks.iter().map(|b| b.iter().sum::<f64>() / b.len() as f64).collect();
    let centres: Vec<f64> = (0..8).map(|k| 0.9 + 0.2 * k as f64).collect();
    let (slope, se) = slope_se(&centres, &means);
    let mean = stat(&means);
    let (steady, steady_se) = (mean.mean, mean.se);
    let m = w.measure();
    eprintln!(
        "drained simple shear: steady tau/sigma_n = {steady:.3} ± {steady_se:.3}, slope {slope:.4} ± {se:.4} per unit γ, eps_v = {:.4}, worst normal stress error {worst_normal:.4}",
        m.eps_v
    );
    assert!(slope.abs() < 3.0 * se, "not steady: slope {slope} ± {se}");
    assert!((slope.abs() + 2.0 * se) * 1.6 < 0.2 * steady, "steadiness not shown: slope {slope} ± {se}");
    // the steady stress ratio of this packing (seed 42) against the ensemble of the same
    // protocol on packings 1–16: within 4 standard deviations of one packing and of the
    // ensemble mean's own error (±0.033, where the window of friction angles 15–35° it
    // replaces was ±0.22)
    let band = 4.0 * (STEADY_SD * STEADY_SD * (1.0 + 1.0 / 16.0)).sqrt();
    assert!((steady - STEADY_MEAN).abs() < band, "tau/sigma_n = {steady}, ensemble {STEADY_MEAN} ± {STEADY_SD}");
    // the servo holds σ_n through the dilatancy of the shear (5 % measured at this rate)
    assert!(worst_normal < 0.08, "normal stress drifted by {worst_normal}");
    // the lateral lengths stay as they were, the volume changes only through y
    let h = w.cell().h;
    let h0 = w.cell().h0;
    assert!((h[0][0] - h0[0][0]).abs() < 1e-9 * h0[0][0] && (h[2][2] - h0[2][2]).abs() < 1e-9 * h0[2][2]);
}

#[test]
fn undrained_cyclic_simple_shear_loses_mean_stress_cycle_after_cycle() {
    // constant volume, γ between ±0.004 at γ̇ = 1e-4, five cycles: the loose packing wants to
    // contract, cannot, and sheds mean stress at every cycle.
    let mut w = sample();
    let (rate, amp) = (1e-4, 0.004);
    let ctl = |r: f64| CellControl::simple_shear(0, 1, r, AxisControl::Rate(0.0));
    w.set_control(ctl(rate)).unwrap();
    let mut p_end = vec![w.measure().p];
    let mut phase = 0;
    // five cycles of 4·amp at γ̇·Δt̃ = 3e-5 per step: 2,667 steps
    until(10_000, "five undrained cycles", || {
        w.step().unwrap();
        let g = w.cell().shear_strain()[2];
        let dir = match phase {
            0 if g >= amp => -1.0,
            1 if g <= -amp => 1.0,
            2 if g >= 0.0 => {
                p_end.push(w.measure().p);
                phase = 0;
                return p_end.len() == 6;
            }
            _ => return false,
        };
        phase += 1;
        w.adjust_control(ctl(dir * rate)).unwrap();
        false
    });
    eprintln!("undrained cyclic simple shear: p at the end of each cycle {p_end:?}");
    for k in 1..p_end.len() {
        assert!(p_end[k] < p_end[k - 1], "cycle {k}: p rose from {} to {}", p_end[k - 1], p_end[k]);
    }
    assert!(w.measure().eps_v.abs() < 1e-12, "undrained: the volume is held");
}

#[test]
fn constant_p_holds_the_mean_stress_and_true_triaxial_holds_b() {
    // triaxial compression at p = σ̃0 to ε_a = 0.03: past ε_a = 0.002 (the servo's transient)
    // p stays within 1 % of the target at every sample
    for (b, what) in [(0.0, "constant p"), (0.5, "true triaxial b = 0.5")] {
        let mut w = sample();
        w.set_control(CellControl::stress_path(1e-5, SIGMA0, b, 1e-3)).unwrap();
        let (mut worst_p, mut worst_b) = (0.0f64, 0.0f64);
        // ε_a = 0.03 at ε̇̃·Δt̃ = 3e-6 per step: 10,000 steps
        until(15_000, what, || {
            w.step().unwrap();
            if w.steps() % 50 != 0 {
                return false;
            }
            let m = w.measure();
            if m.eps_a > 0.002 {
                worst_p = worst_p.max((m.p - SIGMA0).abs() / SIGMA0);
                let s = m.stress;
                // b once the deviator is well developed (q > p/4)
                if m.q > 0.25 * m.p {
                    worst_b = worst_b.max(((s[1][1] - s[0][0]) / (s[2][2] - s[0][0]) - b).abs());
                }
            }
            m.eps_a >= 0.03
        });
        eprintln!("{what}: worst p error {worst_p:.4}, worst b error {worst_b:.4}");
        assert!(worst_p < 0.01, "{what}: p drifted by {worst_p}");
        assert!(worst_b < 0.05, "{what}: b drifted by {worst_b}");
    }
}

#[test]
fn triaxial_extension_is_a_negative_rate() {
    // a negative axial rate lengthens z with the lateral stress held: ε_a < 0, and the axial
    // stress falls below the lateral one (q < 0)
    let mut w = sample();
    w.set_control(CellControl::triaxial(-1e-5, SIGMA0, 1e-3)).unwrap();
    // ε_a = −0.01 at 3e-6 per step: 3,333 steps (a rate of the wrong sign never gets there)
    until(5_000, "extension to ε_a = −0.01", || {
        w.step().unwrap();
        w.cell().strain()[2] <= -0.01
    });
    let m = w.measure();
    assert!(m.eps_a <= -0.01 && m.q < -0.2 * m.p, "eps_a {}, q {}, p {}", m.eps_a, m.q, m.p);
    assert!(w.cell().h[2][2] > w.cell().h0[2][2]);
}

#[test]
fn the_shear_servo_converges_without_tuning() {
    // hold σ_xx = σ_yy = σ_zz = σ̃0 and a shear stress τ = −σ_xy = 0.2·σ̃0 with the default
    // gains: the servo reports convergence (within 1 % of p) and stays there
    let mut w = sample();
    let start = w.steps();
    let target = -0.2 * SIGMA0;
    let held = [(0, 0, SIGMA0), (1, 1, SIGMA0), (2, 2, SIGMA0), (0, 1, target)];
    w.set_control(CellControl::from_velocity_gradient(&[[0.0; 3]; 3], &held, 1e-3)).unwrap();
    let mut events = EventCounts::default();
    let mut converged_at = None;
    for _ in 0..40_000 {
        w.step_with(&mut events).unwrap();
        if events.servo_converged >= 4 && converged_at.is_none() {
            converged_at = Some(w.steps());
        }
        if converged_at.is_some_and(|s| w.steps() >= s + 3000) {
            break;
        }
    }
    let at = converged_at.expect("the four servos did not all converge within 40,000 steps");
    let m = w.measure();
    eprintln!(
        "shear servo: all converged {} steps into the stage; tau = {:.4e} (target {:.4e})",
        at - start,
        tau(&m),
        -target
    );
    assert!((tau(&m) + target).abs() < 0.02 * m.p, "tau = {} after convergence", tau(&m));
}
