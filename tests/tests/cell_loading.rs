//! Loading paths of the general cell on the default packing (1,000 spheres, radii uniform in
//! [R_min, 1.5 R_min], μ = 0.5, compressed isotropically to σ̃0 = 1e-4 with UFR < 1 %): drained
//! simple shear, undrained cyclic simple shear, constant p, true triaxial, extension, and the
//! shear servo.

use std::sync::OnceLock;

use dimdem_core::{AxisControl, CellControl, Damping, EventCounts, Params, TimeStep, World};
use dimdem_tests::loose_packing;

const N: usize = 1000;
const P: usize = 8 * N;
type W = World<f64, N, P>;
const SIGMA0: f64 = 1e-4;

/// The default packing compressed once, shared by the tests (each takes a clone).
fn compressed() -> Box<W> {
    static ONCE: OnceLock<Box<W>> = OnceLock::new();
    ONCE.get_or_init(|| {
        let (side, parts) = loose_packing(N, 0.5, 0.75, 0.3, 42);
        let params = Params { damping: Damping::Ratio(0.1), time_step: TimeStep::Absolute(0.3), ..Params::default() };
        let mut w: Box<W> = Box::new(World::new(params, [side; 3]).unwrap());
        for q in parts {
            w.add_particle(q).unwrap();
        }
        w.set_control(CellControl::isotropic(SIGMA0, 1e-3)).unwrap();
        for _ in 0..200_000 {
            w.step().unwrap();
            if w.steps() % 100 == 0 {
                let m = w.measure();
                if (0..3).all(|a| (m.stress[a][a] - SIGMA0).abs() < 0.01 * SIGMA0) && m.ufr < 0.01 {
                    w.reset_strain_reference();
                    return w;
                }
            }
        }
        panic!("the isotropic stage did not converge");
    })
    .clone()
}

/// τ = −σ_xy (symmetric part): positive when it resists v_x = γ̇·y.
fn tau(m: &dimdem_core::Measures) -> f64 {
    -0.5 * (m.stress[0][1] + m.stress[1][0])
}

/// Mean and standard error of the mean of block means.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

#[test]
fn drained_simple_shear_reaches_a_steady_stress_ratio() {
    // v_x = γ̇·y at γ̇ = 1e-4 (inertial number 1e-2) with σ_yy held at σ̃0, to γ = 2.4 (three
    // flips of the cell). Past γ ≈ 0.7 the packing is at its critical state: τ/σ_n fluctuates
    // about a constant, with a correlation of Δγ ≈ 0.3 (measured in blocks of 0.1). From
    // γ = 0.8 the samples are grouped in eight blocks of Δγ = 0.2, and the means of the first
    // and the last four agree within three standard errors of their difference.
    let mut w = compressed();
    let rate = 1e-4;
    w.set_control(CellControl::simple_shear(0, 1, rate, AxisControl::Stress { target: SIGMA0, max_rate: 1e-3 }))
        .unwrap();
    let mut blocks = vec![Vec::new(); 8];
    let mut worst_normal = 0.0f64;
    let mut peak = 0.0f64;
    loop {
        w.step().unwrap();
        if w.steps() % 100 != 0 {
            continue;
        }
        let g = w.cell().shear_strain()[2];
        let m = w.measure();
        let ratio = tau(&m) / m.stress[1][1];
        peak = peak.max(ratio);
        if g > 0.05 {
            worst_normal = worst_normal.max((m.stress[1][1] - SIGMA0).abs() / SIGMA0);
        }
        if g >= 0.8 {
            let k = (((g - 0.8) / 0.2) as usize).min(7);
            blocks[k].push(ratio);
        }
        if g >= 2.4 {
            break;
        }
    }
    let means: Vec<f64> = blocks.iter().map(|b| b.iter().sum::<f64>() / b.len() as f64).collect();
    let (a, sa) = mean_se(&means[..4]);
    let (b, sb) = mean_se(&means[4..]);
    let m = w.measure();
    eprintln!(
        "drained simple shear: peak tau/sigma_n = {peak:.3}, steady {a:.3} ± {sa:.3} then {b:.3} ± {sb:.3}, eps_v = {:.4}, worst normal stress error {worst_normal:.4}",
        m.eps_v
    );
    assert!((a - b).abs() < 3.0 * (sa * sa + sb * sb).sqrt(), "not steady: {a} vs {b}");
    // the steady stress ratio of μ = 0.5 spheres: a friction angle of 15–35 degrees
    assert!(b > 15f64.to_radians().tan() && b < 35f64.to_radians().tan(), "tau/sigma_n = {b}");
    assert!(peak >= b);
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
    let mut w = compressed();
    let (rate, amp) = (1e-4, 0.004);
    let ctl = |r: f64| CellControl::simple_shear(0, 1, r, AxisControl::Rate(0.0));
    w.set_control(ctl(rate)).unwrap();
    let mut p_end = vec![w.measure().p];
    let mut phase = 0;
    while p_end.len() < 6 {
        w.step().unwrap();
        let g = w.cell().shear_strain()[2];
        let dir = match phase {
            0 if g >= amp => -1.0,
            1 if g <= -amp => 1.0,
            2 if g >= 0.0 => {
                p_end.push(w.measure().p);
                phase = 0;
                continue;
            }
            _ => continue,
        };
        phase += 1;
        w.adjust_control(ctl(dir * rate)).unwrap();
    }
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
        let mut w = compressed();
        w.set_control(CellControl::stress_path(1e-5, SIGMA0, b, 1e-3)).unwrap();
        let (mut worst_p, mut worst_b) = (0.0f64, 0.0f64);
        loop {
            w.step().unwrap();
            if w.steps() % 50 != 0 {
                continue;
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
            if m.eps_a >= 0.03 {
                break;
            }
        }
        eprintln!("{what}: worst p error {worst_p:.4}, worst b error {worst_b:.4}");
        assert!(worst_p < 0.01, "{what}: p drifted by {worst_p}");
        assert!(worst_b < 0.05, "{what}: b drifted by {worst_b}");
    }
}

#[test]
fn triaxial_extension_is_a_negative_rate() {
    // a negative axial rate lengthens z with the lateral stress held: ε_a < 0, and the axial
    // stress falls below the lateral one (q < 0)
    let mut w = compressed();
    w.set_control(CellControl::triaxial(-1e-5, SIGMA0, 1e-3)).unwrap();
    while w.cell().strain()[2] > -0.01 {
        w.step().unwrap();
    }
    let m = w.measure();
    assert!(m.eps_a <= -0.01 && m.q < -0.2 * m.p, "eps_a {}, q {}, p {}", m.eps_a, m.q, m.p);
    assert!(w.cell().h[2][2] > w.cell().h0[2][2]);
}

#[test]
fn the_shear_servo_converges_without_tuning() {
    // hold σ_xx = σ_yy = σ_zz = σ̃0 and a shear stress τ = −σ_xy = 0.2·σ̃0 with the default
    // gains: the servo reports convergence (within 1 % of p) and stays there
    let mut w = compressed();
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
