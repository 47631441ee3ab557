//! Stability on both sides of the bound (docs/PHYSICS.md §3).

use core::cell::Cell;
use dimdem_core::{
    Bound, CellControl, Damping, Leapfrog, Libm, Material, Params, Particle, StabilityPolicy, StepError, TimeStep,
    World,
};
use dimdem_tests::prop::runner;
use dimdem_tests::{explicit_step_stable, omega_max_below, true_omega_max};
use proptest::prelude::*;

/// Largest |x| over `steps` steps of x'' = −ω²x − 2ξω x' from x = 1, v = 0, centred damping
/// (the kernel's own integrator).
fn centred_peak(omega: f64, xi: f64, dt: f64, steps: usize) -> f64 {
    let lf = Leapfrog::<f64>::new(dt, 2.0 * omega * xi);
    let (mut x, mut v, mut peak) = (1.0f64, 0.0f64, 0.0f64);
    for _ in 0..steps {
        v = lf.kick(v, -omega * omega * x);
        x += dt * v;
        peak = peak.max(x.abs());
    }
    peak
}

/// The same with the common lagged damping v' = v + Δt·(a − α·v) (written here, not in the kernel).
fn lagged_peak(omega: f64, xi: f64, dt: f64, steps: usize) -> f64 {
    let alpha = 2.0 * omega * xi;
    let (mut x, mut v, mut peak) = (1.0f64, 0.0f64, 0.0f64);
    for _ in 0..steps {
        v += dt * (-omega * omega * x - alpha * v);
        x += dt * v;
        peak = peak.max(x.abs());
    }
    peak
}

/// ω in [0.01, 100] (log-uniform), ξ in [0, 2] and ωΔt drawn on its own: below the bound in
/// [0.05, 1.98] or above it in [2.02, 4].
fn oscillator(below: bool) -> impl Strategy<Value = (f64, f64, f64)> {
    let r = if below { 0.05f64..1.98 } else { 2.02f64..4.0 };
    (-2.0f64..2.0, 0.0f64..2.0, r).prop_map(|(lw, xi, r)| (10f64.powf(lw), xi, r))
}

#[test]
fn centred_damping_stable_below_two_and_unstable_above_for_any_xi() {
    // Below ωΔt = 2 the undamped leapfrog keeps |x| ≤ 1/√(1 − (ωΔt/2)²) (its invariant; from
    // x = 1, v = 0), and centred damping only lowers it. Above, the amplification of the slowest
    // case (ωΔt = 2.02, ξ = 2) is |λ| ≥ 1.0099: more than 1e8 in 2,000 steps. Δt = r/ω with ω
    // and r drawn independently, so ω does not cancel out of the scheme's coefficients.
    runner(256)
        .run(&oscillator(true), |(w, xi, r)| {
            let below = centred_peak(w, xi, r / w, 4000);
            let invariant = 1.0 / (1.0 - 0.25 * r * r).sqrt();
            prop_assert!(below <= invariant * (1.0 + 1e-9), "ω={w} ξ={xi} ωΔt={r}: {below} > {invariant}");
            Ok(())
        })
        .unwrap();
    runner(256)
        .run(&oscillator(false), |(w, xi, r)| {
            let above = centred_peak(w, xi, r / w, 2000);
            prop_assert!(above > 1e6, "ω={w} ξ={xi} ωΔt={r}: {above}");
            Ok(())
        })
        .unwrap();
}

#[test]
fn the_kernel_damps_stably_where_lagged_damping_fails() {
    // The lagged scheme v' = v + Δt·(a − α·v) is unstable from ωΔt = 2(√(1+ξ²) − ξ), well below
    // 2 when ξ is large (0.83 at ξ = 1, 0.47 at ξ = 2). The kernel's centred damping is stable to
    // ωΔt = 2 for any ξ. The jammed lattice (random velocities, frictionless), mass-damped at
    // ξ ∈ [1, 2] of its true highest frequency ω (α̃ = 2ξω), stepped at 0.97 of the kernel's
    // rigorous bound: ωΔt ≈ 0.96 (the frictionless bound is about twice the truth here), above
    // the lagged limit by a margin checked here, where the lagged oscillator (written below)
    // grows by more than 1e3. The kernel must take every step and lose energy: a kernel that
    // damped in the lagged way would blow up.
    let (side, parts) = sc_lattice(0.02);
    let truth = true_omega_max(&parts, [side; 3], &Material { friction: 0.0, ..Material::default() }, false);
    runner(16)
        .run(&(1.0f64..2.0), |xi| {
            let params = Params {
                damping: Damping::Coefficient(2.0 * xi * truth),
                policy: StabilityPolicy::Rigorous,
                ..Params::default()
            };
            let mut w = jiggled_lattice(params);
            let dt = 0.97 * w.dt_crit_rigorous();
            w.set_time_step(TimeStep::Absolute(dt)).unwrap();
            let lagged_limit = 2.0 * ((1.0 + xi * xi).sqrt() - xi);
            prop_assert!(truth * dt > 1.05 * lagged_limit, "ξ={xi}: ωΔt {} not above {lagged_limit}", truth * dt);
            prop_assert!(lagged_peak(truth, xi, dt, 2000) > 1e3, "ξ={xi}: the lagged scheme stays bounded");
            let m0 = w.measure();
            let e0 = m0.kinetic + m0.elastic;
            for step in 0..2000 {
                let r = w.step();
                prop_assert!(r.is_ok(), "ξ={xi}, step {step}: {r:?}");
            }
            let m = w.measure();
            let e = m.kinetic + m.elastic;
            prop_assert!(e < e0, "ξ={xi}: energy rose from {e0} to {e}");
            Ok(())
        })
        .unwrap();
}

/// A random assembly: 2–30 spheres, radii 0.4–0.6, in a cubic cell of side 2.6–5 (overlaps
/// from none to large), centres at least 0.05 apart.
fn assembly() -> impl Strategy<Value = (f64, Vec<([f64; 3], f64)>, bool)> {
    (2usize..=30, 2.6f64..5.0, any::<bool>()).prop_flat_map(|(n, side, fr)| {
        (Just(side), prop::collection::vec(([0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0], 0.4f64..0.6), n), Just(fr))
            .prop_map(|(side, v, fr)| {
                (side, v.into_iter().map(|(s, r)| ([s[0] * side, s[1] * side, s[2] * side], r)).collect(), fr)
            })
    })
}

/// A graded assembly: 2–30 spheres with radii log-uniform over a ratio of up to 20 (0.25 to 5),
/// packed around the middle of a cell wide enough for the minimum image (overlaps from none to
/// large, a large sphere touching many small ones included), centres at least 0.05 apart.
fn graded_assembly() -> impl Strategy<Value = (f64, Vec<([f64; 3], f64)>, bool)> {
    (2usize..=30, 0.0f64..1.0, 0.5f64..1.5, any::<bool>()).prop_flat_map(|(n, lr, spread, fr)| {
        let ratio = 20f64.powf(lr);
        (prop::collection::vec(([0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0], 0.0f64..1.0), n), Just(fr)).prop_map(
            move |(v, fr)| {
                let radii: Vec<f64> = v.iter().map(|(_, u)| 0.25 * ratio.powf(*u)).collect();
                let r_max = radii.iter().fold(0.0f64, |a, &b| a.max(b));
                let side = 2.0 * (2.0 * r_max + 0.1) * 1.01;
                // the centres in a box of `spread`·(the spheres' own volume)^(1/3) in the middle
                let vol: f64 = radii.iter().map(|&r| dimdem_core::sphere_mass(r)).sum();
                let box_side = (spread * vol.cbrt()).min(side);
                let spheres = v
                    .iter()
                    .zip(&radii)
                    .map(|((s, _), &r)| (s.map(|x| side / 2.0 + (x - 0.5) * box_side), r))
                    .collect();
                (side, spheres, fr)
            },
        )
    })
}

/// Cundall's local damping α_l: none half of the time, else 0.05 to 0.7.
fn local() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 0.05f64..0.7]
}

/// The restitution of the contact dashpots: none (1) half of the time, else 0.05 to 1.
fn restitution() -> impl Strategy<Value = f64> {
    prop_oneof![Just(1.0), 0.05f64..1.0]
}

/// Mass damping: ξ (none half of the time, else up to 0.3) and whether it acts on the spins.
fn damping() -> impl Strategy<Value = (f64, bool)> {
    (prop_oneof![Just(0.0), 0.0f64..0.3], any::<bool>())
}

fn world_at_rest(side: f64, spheres: &[([f64; 3], f64)], m: Material) -> Option<Box<Assembly>> {
    world_with(Params { material: m, ..Params::default() }, side, spheres)
}

/// The world of the random assemblies: up to 32 spheres, room for rolling histories (one type
/// for every test here, one copy of the step to compile).
type Assembly = World<f64, 32, 512, Libm, 512>;

/// A world of `spheres` in a cubic cell of side `side`, prepared, or `None` if the kernel
/// refuses it (a sphere outside the cell, too many pairs).
fn world_with(params: Params, side: f64, spheres: &[([f64; 3], f64)]) -> Option<Box<Assembly>> {
    let mut w = Box::new(Assembly::new(params, [side; 3]).ok()?);
    for (x, r) in spheres {
        w.add_particle(Particle { position: *x, radius: *r, ..Default::default() }).ok()?;
    }
    w.prepare().ok()?;
    Some(w)
}

/// Whether two centres of `parts` (almost) coincide in the periodic cubic cell of side `side`
/// (closer than 0.05): no normal direction, so such cases are set aside, and counted.
fn centres_coincide(parts: &[Particle], side: f64) -> bool {
    (0..parts.len()).any(|a| {
        (a + 1..parts.len()).any(|b| {
            let mut d2 = 0.0;
            for k in 0..3 {
                let mut x = parts[a].position[k] - parts[b].position[k];
                x -= side * (x / side).round();
                d2 += x * x;
            }
            d2 < 0.05 * 0.05
        })
    })
}

/// The ceiling of the bound over the truth that the bound's construction guarantees, squared:
/// for the sphere i whose row sets ω̃_b² = Σ_c w_i^c, ω_true² is at least the largest eigenvalue
/// of i's own translational block, at least its trace over 3, Σ_c (k_n + 2k_t)/(3m_i); and each
/// w_i^c is at most max(1, 3.5κ)·k_n·(1 + m_i/m_j)/m_i (κ = k_t/k_n = 4G*/E*, a_i²/I_i ≤ 2.5/m_i
/// since a ≤ R, either split of the contact). So bound/true ≤ √(3·max(1, 3.5κ)·(1 + ρ)/(1 + 2κ))
/// with ρ the largest mass ratio (κ = 0 when frictionless). Without rolling resistance.
fn tightness_ceiling2(spheres: &[([f64; 3], f64)], m: &Material, frictional: bool) -> f64 {
    let (lo, hi) = spheres.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), s| (lo.min(s.1), hi.max(s.1)));
    let rho = (hi / lo).powi(3);
    let kappa = if frictional { 4.0 * m.g_star() / m.e_star() } else { 0.0 };
    3.0 * (3.5 * kappa).max(1.0) * (1.0 + rho) / (1.0 + 2.0 * kappa)
}

/// The kernel's bound against the true ω_max over `cases` of `assemblies`, with rolling
/// friction `mu_r` (which makes every case frictional): the bound may not be below the truth
/// by more than round-off (1e-10 relative), and without rolling resistance it may not be above
/// it by more than [`tightness_ceiling2`] allows. Both are decided by one LDLᵀ factorisation
/// each (is ω²·I − A positive definite?), not by an eigen-solve. Cases the kernel refuses to
/// build or whose centres coincide are counted, and at least `cases/2` must be checked.
fn bound_is_never_below_truth(
    assemblies: impl Strategy<Value = (f64, Vec<([f64; 3], f64)>, bool)>,
    cases: u32,
    mu_r: f64,
) {
    let (checked, refused, coincident) = (Cell::new(0u32), Cell::new(0u32), Cell::new(0u32));
    runner(cases)
        .run(&assemblies, |(side, spheres, frictional)| {
            let frictional = frictional || mu_r > 0.0;
            let m = Material {
                friction: if frictional { 0.5 } else { 0.0 },
                rolling_friction: mu_r,
                ..Material::default()
            };
            let Some(w) = world_at_rest(side, &spheres, m) else {
                refused.set(refused.get() + 1);
                return Ok(());
            };
            let parts: Vec<Particle> = (0..w.len()).map(|i| w.particle(i).unwrap()).collect();
            if centres_coincide(&parts, side) {
                coincident.set(coincident.get() + 1);
                return Ok(());
            }
            let bound = w.omega_bound();
            let cell = [side; 3];
            // (no contacts: bound and truth are 0, and the floor 1e-100 checks that A is zero)
            prop_assert!(
                omega_max_below(&parts, cell, &m, frictional, (bound * (1.0 + 1e-10)).max(1e-100)),
                "bound {bound} below the true highest frequency"
            );
            if mu_r == 0.0 && bound > 0.0 {
                let c = tightness_ceiling2(&spheres, &m, frictional).sqrt();
                prop_assert!(
                    !omega_max_below(&parts, cell, &m, frictional, bound / c),
                    "bound {bound} more than {c} times the true highest frequency"
                );
            }
            checked.set(checked.get() + 1);
            Ok(())
        })
        .unwrap();
    let (c, r, k) = (checked.get(), refused.get(), coincident.get());
    eprintln!("{c} of {cases} cases checked ({r} refused by the kernel, {k} with coincident centres)");
    assert!(2 * c >= cases, "too few cases checked: {c} of {cases}");
}

#[test]
fn rigorous_bound_is_never_below_the_true_highest_frequency() {
    bound_is_never_below_truth(assembly(), 64, 0.0);
}

/// The same with rolling resistance, whose spring k_r = 2.25·k_n·μ_r²·R*² acts on the spins'
/// difference: at μ_r = 0.1 (typical) and 1 (k_r a sizeable part of the rotational stiffness),
/// equal and graded spheres.
#[test]
fn rigorous_bound_holds_with_rolling_resistance() {
    for mu_r in [0.1, 1.0] {
        bound_is_never_below_truth(assembly(), 32, mu_r);
        bound_is_never_below_truth(graded_assembly(), 32, mu_r);
    }
}

/// With contact dashpots (e drawn from 0.05 to 1, frictional or not, equal and graded spheres,
/// at rest): the step 2/ω̃_b the kernel allows, less round-off, is stable for the true A and D,
/// λ_max(Δt²A + 2ΔtD) < 4 ([`explicit_step_stable`]). Cases set aside counted.
#[test]
fn rigorous_bound_holds_with_dashpots() {
    let (checked, aside) = (Cell::new(0u32), Cell::new(0u32));
    for graded in [false, true] {
        let assemblies = if graded { graded_assembly().boxed() } else { assembly().boxed() };
        runner(32)
            .run(&(assemblies, 0.05f64..1.0), |((side, spheres, frictional), e)| {
                let m =
                    Material { friction: if frictional { 0.5 } else { 0.0 }, restitution: e, ..Material::default() };
                let Some(w) = world_at_rest(side, &spheres, m) else {
                    aside.set(aside.get() + 1);
                    return Ok(());
                };
                let parts: Vec<Particle> = (0..w.len()).map(|i| w.particle(i).unwrap()).collect();
                if centres_coincide(&parts, side) || w.omega_bound() == 0.0 {
                    aside.set(aside.get() + 1);
                    return Ok(());
                }
                let dt = 2.0 / (w.omega_bound() * (1.0 + 1e-10));
                prop_assert!(
                    explicit_step_stable(&parts, [side; 3], &m, frictional, dt, 1.0),
                    "e={e}: the bound's step {dt} is beyond the explicit limit"
                );
                checked.set(checked.get() + 1);
                Ok(())
            })
            .unwrap();
    }
    let (c, a) = (checked.get(), aside.get());
    eprintln!("{c} of 64 cases checked ({a} set aside)");
    assert!(c >= 32, "too few cases checked: {c} of 64");
}

/// The same at size ratios up to 20, where the bound's mass scaling matters: a large sphere's
/// row weighs each small partner by √(m_small/m_large).
#[test]
fn rigorous_bound_holds_at_size_ratios_up_to_20() {
    bound_is_never_below_truth(graded_assembly(), 64, 0.0);
}

/// A periodic 3×3×3 simple cubic lattice of equal spheres (radius 0.5, so ω̃_paper = 2) with
/// overlap δ = `rel`·R at every contact: coordination 6.
fn sc_lattice(rel: f64) -> (f64, Vec<Particle>) {
    let spacing = 1.0 - rel * 0.5;
    let mut v = Vec::new();
    for k in 0..27 {
        let (x, y, z) = ((k % 3) as f64, ((k / 3) % 3) as f64, (k / 9) as f64);
        v.push(Particle { position: [x * spacing, y * spacing, z * spacing], radius: 0.5, ..Default::default() });
    }
    (3.0 * spacing, v)
}

/// The README's table of the heuristic and the bound on the lattice: rows of δ/R, true/paper
/// at μ = 0 and 0.5, bound/true at μ = 0.5.
fn readme_lattice_table() -> Vec<[f64; 4]> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
    let header = "| δ/R | true/paper, μ = 0 | true/paper, μ = 0.5 | bound/true, μ = 0.5 |";
    let start = readme.find(header).expect("the README's lattice table");
    readme[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let v: Vec<f64> = l.split('|').filter_map(|c| c.trim().parse().ok()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

#[test]
fn paper_heuristic_against_the_truth_and_the_kernel_catches_where_it_is_unsafe() {
    // How the paper's ω_max = 1/R_min compares with the true highest eigenfrequency as overlap
    // grows, and how tight the kernel's bound is, row by row against the README's table to the
    // digits it prints (half a unit of the third decimal; the eigen-solve is good to 1e-14);
    // and the kernel refuses the paper's step exactly where it is unsafe.
    eprintln!("delta/R   true/paper (frictionless)   true/paper (mu=0.5)   bound/true (mu=0.5)");
    let table = readme_lattice_table();
    assert_eq!(table.len(), 7, "the README's lattice table has a row per δ/R");
    for row in table {
        let rel = row[0];
        let (side, parts) = sc_lattice(rel);
        let mut ratios = [0.0; 3];
        for (k, mu) in [0.0, 0.5].into_iter().enumerate() {
            let mut params =
                Params { time_step: TimeStep::Absolute(1.0), policy: StabilityPolicy::Paper, ..Params::default() };
            params.material.friction = mu;
            let mut w = Box::new(World::<f64, 27, 256>::new(params, [side; 3]).unwrap());
            for p in &parts {
                w.add_particle(*p).unwrap();
            }
            w.prepare().unwrap();
            let truth = true_omega_max(
                &(0..27).map(|i| w.particle(i).unwrap()).collect::<Vec<_>>(),
                [side; 3],
                &params.material,
                mu > 0.0,
            );
            ratios[k] = truth / 2.0;
            let before = w.checksum();
            let r = w.step();
            if truth * w.dt_crit_paper() >= 2.0 {
                // the heuristic step is unstable here: the kernel must refuse it
                assert!(
                    matches!(r, Err(StepError::Unstable { bound: Bound::Rigorous, .. })),
                    "rel={rel} mu={mu}: {r:?}"
                );
                assert_eq!(w.checksum(), before);
            }
            if k == 1 {
                ratios[2] = w.omega_bound() / truth;
                eprintln!("{rel:<9} {:<27.4} {:<21.4} {:.4}", ratios[0], ratios[1], ratios[2]);
            }
        }
        for c in 0..3 {
            assert!(
                (ratios[c] - row[c + 1]).abs() <= 5e-4 + 1e-9,
                "δ/R = {rel}: column {} is {} in the README, {} here",
                c + 2,
                row[c + 1],
                ratios[c]
            );
        }
        if rel <= 0.01 {
            assert!(ratios[1] < 1.0, "at small overlap the heuristic is safe (true/paper = {})", ratios[1]);
        }
    }
    // at δ/R = 0.3 the heuristic is unsafe for frictional spheres
    let (side, parts) = sc_lattice(0.3);
    let t = true_omega_max(&parts, [side; 3], &Material::default(), true);
    assert!(t > 2.0, "expected the heuristic to be unsafe at delta/R = 0.3, true ω = {t}");
}

/// The jammed lattice (δ/R = 0.02) with small random velocities, frictionless, in a fixed
/// cell, prepared: the world of the second-order tests.
fn jiggled_lattice(mut params: Params) -> Box<World<f64, 27, 256, Libm>> {
    let (side, mut parts) = sc_lattice(0.02);
    let mut rng = dimdem_tests::SplitMix64(9);
    for p in &mut parts {
        p.velocity = [rng.range(-1e-3, 1e-3), rng.range(-1e-3, 1e-3), rng.range(-1e-3, 1e-3)];
    }
    params.material.friction = 0.0;
    let mut w = Box::new(World::<f64, 27, 256, Libm>::new(params, [side; 3]).unwrap());
    for p in &parts {
        w.add_particle(*p).unwrap();
    }
    w.set_control(CellControl::fixed()).unwrap();
    w.prepare().unwrap();
    w
}

#[test]
fn stepping_just_below_the_bound_keeps_energy_bounded_and_second_order() {
    // A jammed lattice with random velocities, no damping, frictionless, fixed cell: the
    // leapfrog's energy error is O((ωΔt)²); halving Δt must cut the largest deviation by
    // about 4 (second order; accept 2.5–6 for the nonlinearity of Hertz contacts).
    let run = |dt: f64, steps: usize, xi: f64| {
        let mut w = jiggled_lattice(Params {
            time_step: TimeStep::Absolute(dt),
            damping: Damping::Ratio(xi),
            policy: StabilityPolicy::Rigorous,
            ..Params::default()
        });
        let m0 = w.measure();
        let e0 = m0.kinetic + m0.elastic;
        let (mut dev, mut emax, mut last, mut dtc) = (0.0f64, e0, e0, w.dt_crit_rigorous());
        for _ in 0..steps {
            if w.step().is_err() {
                return (f64::NAN, f64::NAN, f64::NAN, dtc);
            }
            dtc = dtc.min(w.dt_crit_rigorous());
            let m = w.measure();
            let e = m.kinetic + m.elastic;
            dev = dev.max((e - e0).abs() / e0);
            emax = emax.max(e);
            last = e;
        }
        (dev, emax / e0, last / e0, dtc)
    };
    // The bound moves with the overlaps and anticipates each pair's closing over the step, so
    // it depends on Δt itself: iterate Δt = 0.9·min(bound over the run at Δt) to a fixed point.
    let mut dt = 0.1;
    for _ in 0..6 {
        let (_, _, _, dtc) = run(dt, (400.0 / dt) as usize, 0.0);
        dt = 0.9 * dtc;
    }
    let steps = (400.0 / dt) as usize;
    let (d1, _, _, _) = run(dt, steps, 0.0);
    let (d2, _, _, _) = run(dt / 2.0, 2 * steps, 0.0);
    eprintln!("energy deviation at 0.9 dt_crit: {d1:.3e}; at half that step: {d2:.3e}; ratio {:.2}", d1 / d2);
    assert!(d1 < 0.5, "bounded just below the bound");
    assert!(d1 / d2 > 2.5 && d1 / d2 < 6.0, "second order: {}", d1 / d2);
    // with damping and no external work the energy falls: its largest value is the start
    // (to the integrator's O((ωΔt)²) oscillation, below the undamped deviation)
    let (_, emax, last, _) = run(dt, steps, 0.05);
    assert!(last < 1.0 && emax <= 1.0 + d1, "emax {emax}, last {last}");
}

#[test]
fn a_step_above_the_rigorous_bound_is_refused_and_nothing_changes() {
    let (side, parts) = sc_lattice(0.05);
    let mut w = Box::new(
        World::<f64, 27, 256>::new(Params { policy: StabilityPolicy::Rigorous, ..Params::default() }, [side; 3])
            .unwrap(),
    );
    for p in &parts {
        w.add_particle(*p).unwrap();
    }
    w.prepare().unwrap();
    let dtc = w.dt_crit_rigorous();
    w.set_time_step(TimeStep::Absolute(1.01 * dtc)).unwrap();
    let before = w.checksum();
    match w.step() {
        Err(StepError::Unstable { dt, dt_crit, bound: Bound::Rigorous }) => {
            assert_eq!(dt_crit, dtc);
            assert_eq!(dt, 1.01 * dtc);
        }
        r => panic!("{r:?}"),
    }
    assert_eq!(w.checksum(), before);
    w.set_time_step(TimeStep::Absolute(0.99 * dtc)).unwrap();
    w.step().unwrap();
}

#[test]
fn an_adaptive_step_never_reaches_the_true_stability_limit() {
    // Random assemblies (overlaps from none to large, so the spheres fly apart), frictional or
    // not, damped or not (spins too, or not: centred damping never lowers the limit), with
    // local damping or not, with contact dashpots or not, with an adaptive step at a random
    // safety: before every fourth step the step the kernel is about to take is stable for the
    // true stiffness A and dashpot damping D of the state, λ_max((1 + α_l)·(Δt²A + 2ΔtD)) < 4
    // (without dashpots: Δt·ω_true·√(1 + α_l) < 2), decided by one LDLᵀ factorisation of
    // (2/Δt)²·I − (1 + α_l)·(A + (2/Δt)·D). A step may be refused for moving a sphere too far
    // (the dynamics of a large overlap), never for instability. Cases set aside (the kernel
    // refuses to build them, coincident centres) are counted; at least half must be checked.
    let (checked, states, aside) = (Cell::new(0u32), Cell::new(0u32), Cell::new(0u32));
    let cases = 12;
    runner(cases)
        .run(
            &(assembly(), 0.3f64..0.95, damping(), local(), restitution()),
            |((side, spheres, frictional), safety, (xi, damp_rotations), local_damping, restitution)| {
                let mut params = Params {
                    time_step: TimeStep::Adaptive { safety },
                    damping: Damping::Ratio(xi),
                    damp_rotations,
                    local_damping,
                    ..Params::default()
                };
                params.material.friction = if frictional { 0.5 } else { 0.0 };
                params.material.restitution = restitution;
                let Some(mut w) = world_with(params, side, &spheres) else {
                    aside.set(aside.get() + 1);
                    return Ok(());
                };
                for step in 0..24 {
                    if step % 4 == 0 {
                        let parts: Vec<Particle> = (0..w.len()).map(|i| w.particle(i).unwrap()).collect();
                        if centres_coincide(&parts, side) {
                            break;
                        }
                        // local damping stiffens what the step sees by up to 1 + α_l
                        let m = &params.material;
                        prop_assert!(
                            explicit_step_stable(&parts, [side; 3], m, frictional, w.dt(), 1.0 + local_damping),
                            "step {step}: dt {} beyond the explicit limit (e = {restitution})",
                            w.dt()
                        );
                        prop_assert!(w.dt() * w.omega_bound() <= 2.0 * safety * (1.0 + 1e-12));
                        states.set(states.get() + 1);
                    }
                    match w.step() {
                        Ok(()) => {}
                        Err(e @ StepError::Unstable { .. }) => prop_assert!(false, "refused as unstable: {e}"),
                        Err(_) => break,
                    }
                }
                checked.set(checked.get() + 1);
                Ok(())
            },
        )
        .unwrap();
    let (c, n, a) = (checked.get(), states.get(), aside.get());
    eprintln!("{c} of {cases} cases checked, {n} states ({a} set aside)");
    assert!(2 * c >= cases && n >= 2 * c, "too few cases checked: {c} of {cases}, {n} states");
}

#[test]
fn the_adaptive_leapfrog_is_second_order() {
    // The jammed lattice of the fixed-step test, undamped and frictionless, to the same time
    // with an adaptive step at safety s and s/2: every step halves, and the largest energy
    // deviation falls by about 4 (accept 2.5–6, as for the fixed step).
    let run = |safety: f64| {
        let params =
            Params { time_step: TimeStep::Adaptive { safety }, damping: Damping::Ratio(0.0), ..Params::default() };
        let mut w = jiggled_lattice(params);
        let m0 = w.measure();
        let e0 = m0.kinetic + m0.elastic;
        let (mut dev, mut lo, mut hi) = (0.0f64, f64::INFINITY, 0.0f64);
        // (a budget of 100·400/safety steps, a hundredth of the step it takes, so that a
        // collapsing step fails the test instead of hanging it)
        dimdem_tests::stats::until((100.0 * 400.0 / safety) as u64, "the adaptive lattice run", || {
            w.step().unwrap();
            lo = lo.min(w.dt_prev());
            hi = hi.max(w.dt_prev());
            let m = w.measure();
            dev = dev.max((m.kinetic + m.elastic - e0).abs() / e0);
            w.time() >= 400.0
        });
        (dev, lo, hi)
    };
    let (d1, lo, hi) = run(0.8);
    let (d2, _, _) = run(0.4);
    eprintln!("energy deviation at safety 0.8: {d1:.3e} (dt {lo:.4}..{hi:.4}); at 0.4: {d2:.3e}; ratio {:.2}", d1 / d2);
    assert!(hi > lo, "the step varied");
    assert!(d1 < 0.5, "bounded");
    assert!(d1 / d2 > 2.5 && d1 / d2 < 6.0, "second order: {}", d1 / d2);
}

/// A frictionless chain of four spheres of radius ½ along x, periodic, each pressed into its
/// neighbours by `overlap` and at rest, the alternate ones nudged by ±`v0`: its highest mode
/// (neighbours in opposition) has ω² = 4k/m and the dashpots damp it at ζ = c/√(k·m) (c the
/// pair's c_n), and the kernel's rows are exact for it (W = 4k/m, V = 4c/m).
fn chain(params: Params, overlap: f64, v0: f64) -> Box<World<f64, 4, 16, Libm>> {
    let s = 1.0 - overlap;
    let mut params = params;
    params.material.friction = 0.0;
    params.policy = StabilityPolicy::Rigorous;
    let mut w = Box::new(World::<f64, 4, 16, Libm>::new(params, [4.0 * s, 4.0, 4.0]).unwrap());
    for k in 0..4 {
        let v = if k % 2 == 0 { v0 } else { -v0 };
        w.add_particle(Particle {
            position: [0.3 + k as f64 * s, 2.0, 2.0],
            radius: 0.5,
            velocity: [v, 0.0, 0.0],
            ..Default::default()
        })
        .unwrap();
    }
    w.set_control(CellControl::fixed()).unwrap();
    w.prepare().unwrap();
    w
}

#[test]
fn dashpots_are_stable_below_their_bound_which_is_the_lagged_limit() {
    // The dashpots are explicit (they take the velocity half a step old), so a mode of
    // frequency ω and damping ratio ζ is stable only for ωΔt < 2(√(1 + ζ²) − ζ), far below 2
    // for strong damping (dashpot.rs). The kernel's bound must be that limit where its rows are
    // exact (the chain's top mode; ≤ 3 % below it for the stiffness growth it anticipates), the
    // kernel must take every step below it and lose energy, and refuse every step above it
    // leaving the state as it was. e from 0.05 to 0.99, overlaps δ/R from 1e-3 to 0.1, steps
    // drawn on either side.
    let (below, above) = (Cell::new(0usize), Cell::new(0usize));
    let cases = (0.05f64..0.99, -3.0f64..-1.0, prop_oneof![0.05f64..0.98, 1.001f64..1.5]);
    runner(64)
        .run(&cases, |(e, log_overlap, r)| {
            let overlap = 0.5 * 10f64.powf(log_overlap);
            let mut params = Params { damping: Damping::Ratio(0.0), ..Params::default() };
            params.material.restitution = e;
            let m = dimdem_core::sphere_mass(0.5);
            let k = 2.0 * params.material.e_star() * (0.25 * overlap).sqrt();
            let omega = (4.0 * k / m).sqrt();
            let c = dimdem_core::dashpot::damping_factor(e) * (k * m / 2.0).sqrt();
            let zeta = c / (k * m).sqrt();
            let lagged = 2.0 * ((1.0 + zeta * zeta).sqrt() - zeta) / omega;
            let mut w = chain(params, overlap, 1e-4 * overlap * omega);
            let dtc = w.dt_crit_rigorous();
            prop_assert!(
                dtc <= lagged && dtc > 0.97 * lagged,
                "e={e} δ={overlap}: bound {dtc} against the lagged limit {lagged}"
            );
            w.set_time_step(TimeStep::Absolute(r * dtc)).unwrap();
            if r > 1.0 {
                let before = w.checksum();
                let refused = matches!(w.step(), Err(StepError::Unstable { bound: Bound::Rigorous, .. }));
                prop_assert!(refused && w.checksum() == before, "e={e} δ={overlap} Δt/Δt_b={r}: taken");
                above.set(above.get() + 1);
                return Ok(());
            }
            // the oscillation's energy: kinetic and elastic less the chain's at rest
            let rest = chain(params, overlap, 0.0).measure().elastic;
            let energy = |w: &World<f64, 4, 16, Libm>| {
                let m = w.measure();
                m.kinetic + (m.elastic - rest)
            };
            let start = energy(&w);
            for step in 0..3000 {
                let s = w.step();
                prop_assert!(s.is_ok(), "e={e} δ={overlap} Δt/Δt_b={r}, step {step}: {s:?}");
            }
            let end = energy(&w);
            prop_assert!(end.is_finite() && end < start, "e={e} δ={overlap} Δt/Δt_b={r}: {start} → {end}");
            below.set(below.get() + 1);
            Ok(())
        })
        .unwrap();
    let (below, above) = (below.get(), above.get());
    assert!(below >= 16 && above >= 16, "cases below {below}, above {above}");
}
