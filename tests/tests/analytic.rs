//! Analytic references (docs/PHYSICS.md §8): head-on Hertz impact, measured order of accuracy.

use dimdem_core::{Damping, Material, Params, Particle, StabilityPolicy, TimeStep, World};

struct Impact {
    contact_time: f64,
    peak_overlap: f64,
    restitution: f64,
}

/// Two spheres approaching head-on along x at relative speed `v`, no mass damping, no friction,
/// local damping `local` (α_l), total momentum zero; contact start and end found by linear
/// interpolation of the gap between steps.
fn impact(r1: f64, r2: f64, v: f64, dt: f64, local: f64) -> Impact {
    impact_with(r1, r2, v, dt, local, 1.0)
}

/// [`impact`] with contact dashpots of restitution `restitution`.
fn impact_with(r1: f64, r2: f64, v: f64, dt: f64, local: f64, restitution: f64) -> Impact {
    let mut params = Params {
        damping: Damping::Ratio(0.0),
        local_damping: local,
        time_step: TimeStep::Absolute(dt),
        policy: StabilityPolicy::Rigorous,
        ..Params::default()
    };
    params.material.friction = 0.0;
    params.material.restitution = restitution;
    let side = 4.0 * (r1 + r2) + 2.0;
    let mut w = Box::new(World::<f64, 2, 4>::new(params, [side; 3]).unwrap());
    let gap0 = 0.01 * (r1 + r2);
    let (m1, m2) = (dimdem_core::sphere_mass(r1), dimdem_core::sphere_mass(r2));
    // zero total momentum
    let (v1, v2) = (v * m2 / (m1 + m2), -v * m1 / (m1 + m2));
    w.add_particle(Particle { position: [1.0, 1.0, 1.0], radius: r1, velocity: [v1, 0.0, 0.0], ..Default::default() })
        .unwrap();
    w.add_particle(Particle {
        position: [1.0 + r1 + r2 + gap0, 1.0, 1.0],
        radius: r2,
        velocity: [v2, 0.0, 0.0],
        ..Default::default()
    })
    .unwrap();
    let gap = |w: &World<f64, 2, 4>| {
        let (a, b) = (w.particle(0).unwrap(), w.particle(1).unwrap());
        b.position[0] - a.position[0] - r1 - r2
    };
    let (mut t, mut g_prev) = (0.0, gap(&w));
    let (mut t_in, mut t_out, mut peak) = (None, None, 0.0f64);
    while t_out.is_none() {
        w.step().unwrap();
        t += dt;
        let g = gap(&w);
        if g_prev > 0.0 && g <= 0.0 {
            t_in = Some(t - dt * g / (g - g_prev));
        }
        if g_prev <= 0.0 && g > 0.0 && t_in.is_some() {
            t_out = Some(t - dt * g / (g - g_prev));
        }
        peak = peak.max(-g);
        g_prev = g;
        assert!(t < 1e7, "no rebound");
    }
    let (a, b) = (w.particle(0).unwrap(), w.particle(1).unwrap());
    Impact {
        contact_time: t_out.unwrap() - t_in.unwrap(),
        peak_overlap: peak,
        restitution: -(a.velocity[0] - b.velocity[0]) / v,
    }
}

#[test]
fn hertz_head_on_impact_duration_overlap_restitution_and_order() {
    let es = Material::default().e_star();
    for (r1, r2, v) in [(0.5, 0.5, 1e-3), (0.5, 0.75, 1e-2), (0.5, 1.0, 1e-4)] {
        let (m1, m2) = (dimdem_core::sphere_mass(r1), dimdem_core::sphere_mass(r2));
        let ms = m1 * m2 / (m1 + m2);
        let rs = r1 * r2 / (r1 + r2);
        let tc = 2.868 * (ms * ms / (rs * es * es * v)).powf(0.2);
        let dmax = (15.0 * ms * v * v / (16.0 * es * rs.sqrt())).powf(0.4);
        let runs: Vec<Impact> = [50.0, 100.0, 200.0, 400.0].iter().map(|k| impact(r1, r2, v, tc / k, 0.0)).collect();
        // Richardson: successive differences fall as Δt² (order between 1.8 and 2.2)
        let order = |f: &dyn Fn(&Impact) -> f64| {
            let d1 = (f(&runs[1]) - f(&runs[0])).abs();
            let d2 = (f(&runs[2]) - f(&runs[1])).abs();
            let d3 = (f(&runs[3]) - f(&runs[2])).abs();
            ((d1 / d2).log2(), (d2 / d3).log2())
        };
        let (o1, o2) = order(&|i: &Impact| i.contact_time);
        let fine = &runs[3];
        eprintln!(
            "R1={r1} R2={r2} v={v}: t_c {:.6} vs {:.6} (rel {:.1e}), delta_max {:.6e} vs {:.6e} (rel {:.1e}), e = {:.8}, order of t_c {o1:.2}, {o2:.2}",
            fine.contact_time,
            tc,
            (fine.contact_time / tc - 1.0).abs(),
            fine.peak_overlap,
            dmax,
            (fine.peak_overlap / dmax - 1.0).abs(),
            fine.restitution
        );
        // 2.868 is the Hertz constant to 4 digits; 400 steps per contact leave ~1e-5
        assert!((fine.contact_time / tc - 1.0).abs() < 5e-4, "t_c");
        assert!((fine.peak_overlap / dmax - 1.0).abs() < 1e-3, "delta_max");
        assert!((fine.restitution - 1.0).abs() < 1e-4, "restitution 1 without damping");
        assert!((1.8..=2.2).contains(&o2), "order of t_c {o1} {o2}");
    }
}

/// Local damping α_l in a head-on impact: the force opposes each sphere's motion while they
/// approach and follows it while they separate (in the frame of zero momentum, where both
/// velocities turn at once), so 1 + α_l times the elastic energy goes in and 1 − α_l times it
/// comes back: e = √((1 − α_l)/(1 + α_l)) for any contact law (local_damping.rs). The
/// discrete error is that of the step where the velocities turn (the factor is taken from the
/// velocity estimated at the step, which is within |a|·Δt̃ of zero): it misassigns a fraction
/// of order (π·Δt̃/t_c)² of the stored energy, so the returned energy e² is off by that over
/// (1 − α_l)/(1 + α_l), and e by half of it. Asserted with a factor 2 for the constant, at
/// 100, 200 and 400 steps per contact; two size ratios, three speeds, four coefficients.
#[test]
fn local_damping_restitution_of_a_head_on_impact() {
    let es = Material::default().e_star();
    for (r1, r2, v) in [(0.5, 0.5, 1e-3), (0.5, 1.0, 1e-2), (0.5, 1.0, 1e-4)] {
        let (m1, m2) = (dimdem_core::sphere_mass(r1), dimdem_core::sphere_mass(r2));
        let (ms, rs) = (m1 * m2 / (m1 + m2), r1 * r2 / (r1 + r2));
        let tc = 2.868 * (ms * ms / (rs * es * es * v)).powf(0.2);
        for alpha in [0.05, 0.2, 0.5, 0.9] {
            let expect = dimdem_core::local_damping::restitution(alpha);
            for steps in [100.0, 200.0, 400.0] {
                let e = impact(r1, r2, v, tc / steps, alpha).restitution;
                let tol = (core::f64::consts::PI / steps).powi(2) * (1.0 + alpha) / (1.0 - alpha);
                let err = (e / expect - 1.0).abs();
                eprintln!("R1={r1} R2={r2} v={v} alpha_l={alpha} t_c/dt={steps}: e = {e:.6} vs {expect:.6}, relative error {err:.2e} (allowed {tol:.2e})");
                assert!(err < tol, "R1={r1} R2={r2} v={v} alpha_l={alpha} t_c/dt={steps}: {e} vs {expect}");
            }
        }
    }
}

/// The dashpots of restitution e ([`dimdem_core::dashpot`]) in a head-on impact return e:
/// LIGGGHTS 3.8 and Yade 2023.02a, with the same law, return 0.1000 / 0.5000 / 0.9000 and
/// 0.1001 / 0.5000 / 0.8999 (two 1 mm spheres, E = 1e7 Pa, ν = 0.3, ρ = 2500, no friction, at
/// 0.1 and 1 m/s; #29). Tsuji's c ∝ δ^{1/4} makes e independent of the speed: three speeds
/// over two decades, two size ratios. The dashpot takes the velocity half a step old, so its
/// impulse is off by a fraction of order ζ·ω·Δt̃ (ζ the damping ratio, ω·t_c ≈ π): the
/// relative error of e is allowed 2π·ζ/(t_c/Δt̃), plus 5e-4 for the Tsuji fit of √(5/6) and
/// the interpolated end of contact (the peers' 4 digits); at e = 0.1, where ζ = 0.54 makes the
/// first-order error dominate, it must fall by at least 4 from 100 to 800 steps per contact.
#[test]
fn dashpot_restitution_of_a_head_on_impact() {
    let es = Material::default().e_star();
    for (r1, r2, v) in [(0.5, 0.5, 1e-3), (0.5, 1.0, 1e-2), (0.5, 1.0, 1e-4)] {
        let (m1, m2) = (dimdem_core::sphere_mass(r1), dimdem_core::sphere_mass(r2));
        let (ms, rs) = (m1 * m2 / (m1 + m2), r1 * r2 / (r1 + r2));
        let tc = 2.868 * (ms * ms / (rs * es * es * v)).powf(0.2);
        for want in [0.1, 0.5, 0.9] {
            let zeta = dimdem_core::dashpot::damping_ratio(want);
            let mut errs = Vec::new();
            for steps in [100.0, 200.0, 400.0, 800.0] {
                let e = impact_with(r1, r2, v, tc / steps, 0.0, want).restitution;
                let err = (e / want - 1.0).abs();
                let tol = 2.0 * core::f64::consts::PI * zeta / steps + 5e-4;
                eprintln!("R1={r1} R2={r2} v={v} e={want} t_c/dt={steps}: e = {e:.6}, relative error {err:.2e} (allowed {tol:.2e})");
                assert!(err < tol, "R1={r1} R2={r2} v={v} e={want} t_c/dt={steps}: {e}");
                errs.push(err);
            }
            if want == 0.1 {
                assert!(errs[3] < errs[0] / 4.0, "R1={r1} R2={r2} v={v}: not converging, {errs:?}");
            }
        }
    }
}

/// Tangential over normal impulse of an oblique impact of two equal spheres with tangential
/// approach speed `vt` and normal approach speed `vn` (no spin at the start, no damping).
fn impulse_ratio(vn: f64, vt: f64, dt: f64) -> f64 {
    let params = Params { damping: Damping::Ratio(0.0), time_step: TimeStep::Absolute(dt), ..Params::default() };
    let mut w = Box::new(World::<f64, 2, 4>::new(params, [10.0; 3]).unwrap());
    w.add_particle(Particle {
        position: [3.0, 3.0, 3.0],
        radius: 0.5,
        velocity: [vn / 2.0, vt / 2.0, 0.0],
        ..Default::default()
    })
    .unwrap();
    w.add_particle(Particle {
        position: [4.0 - 1e-9, 3.0, 3.0],
        radius: 0.5,
        velocity: [-vn / 2.0, -vt / 2.0, 0.0],
        ..Default::default()
    })
    .unwrap();
    let mut touched = false;
    for _ in 0..200_000 {
        w.step().unwrap();
        let c = w.measure().contacts;
        touched |= c > 0;
        if touched && c == 0 {
            break;
        }
    }
    let (a0, a1) = (w.particle(0).unwrap(), w.particle(1).unwrap());
    let m = dimdem_core::sphere_mass(0.5);
    // impulse on sphere 0: normal along −x, tangential along +y (its motion is resisted)
    let jn = m * (vn / 2.0 - a0.velocity[0]);
    let jt = m * (vt / 2.0 - a0.velocity[1]);
    assert!(a1.position[0] > a0.position[0]);
    jt / jn
}

#[test]
fn oblique_impact_sticks_at_low_and_slides_at_high_tangential_speed() {
    // Mindlin with a Coulomb cap: at steep incidence the contact slides throughout, so the
    // tangential impulse is μ times the normal one (measured in the lab frame: the line of
    // centres turns by v_t·t_c/(2R) ≈ 3e-3 rad during the contact, and F_t builds up to the
    // cap over the first steps, together < 1 %); at near-normal incidence it sticks for most of
    // the contact and the ratio is well below μ.
    let mu = 0.5;
    let (vn, dt) = (1e-5, 0.05);
    let grazing = impulse_ratio(vn, 10.0 * vn, dt);
    let normal = impulse_ratio(vn, 0.02 * vn, dt);
    eprintln!("J_t/J_n: {grazing:.6} at v_t/v_n = 10, {normal:.6} at v_t/v_n = 0.02 (mu = {mu})");
    assert!((grazing - mu).abs() < 0.01 * mu, "gross slip: {grazing}");
    assert!(normal > 0.0 && normal < 0.5 * mu, "stick: {normal}");
}
