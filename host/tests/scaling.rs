//! The paper's scaling equivalences (docs/PHYSICS.md §7) through the host's scene conversion: a
//! density-, stiffness- or size-scaled SI scene, made dimensionless by the host, is the
//! unscaled scene at a higher strain rate (and, for stiffness, a higher stress).

use dimdem::run::{execute, prepare, RunOptions};
use dimdem::scene::Scene;

const BASE: &str = r#"units = "si"
[material]
density = DENSITY
youngs_modulus = YOUNGS
poisson = 0.3
friction = 0.5
[particles]
count = 64
radius_min = RMIN
radius_max = RMAX
seed = 5
[numerics]
damping_ratio = 0.2
dt_over_dt_c = 0.4
output_every = 20
[[stage]]
kind = "isotropic"
stress = STRESS
strain_rate = ISO_RATE
ufr_below = 0.05
max_steps = 40000
[[stage]]
kind = "triaxial"
lateral_stress = STRESS
strain_rate = TX_RATE
until_axial_strain = 0.002
"#;

/// Glass beads: ρ = 2500, E = 70 GPa, R = 0.5–0.75 mm, σ0 = 7 MPa, rates 1058.3 and 529.15 /s
/// (2e-4 and 1e-4 per T0: at a hundred times these, the fastest case below, the kernel's limit
/// of 0.01 strain per step at Δt̃ = 0.4 is not exceeded).
fn scene(density: f64, youngs: f64, size: f64, stress: f64, rate: f64) -> String {
    BASE.replace("DENSITY", &format!("{density:e}"))
        .replace("YOUNGS", &format!("{youngs:e}"))
        .replace("RMIN", &format!("{:e}", 0.5e-3 * size))
        .replace("RMAX", &format!("{:e}", 0.75e-3 * size))
        .replace("STRESS", &format!("{stress:e}"))
        .replace("ISO_RATE", &format!("{:e}", 1058.3005244258363 * rate))
        .replace("TX_RATE", &format!("{:e}", 529.1502622129182 * rate))
}

fn parse(t: &str) -> Scene {
    Scene::parse(t, "scaling.toml", std::path::PathBuf::new()).unwrap()
}

/// The run's status ("ok" or its error) and its history rows.
fn history(t: &str, name: &str) -> (String, Vec<Vec<f64>>) {
    let out = std::env::temp_dir().join(format!("dimdem-scaling-{}-{name}", std::process::id()));
    let job = prepare(parse(t)).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    let status = match execute(job, &RunOptions::quiet(out.clone())) {
        Ok(_) => "ok".to_string(),
        Err(f) => f.error.to_string(),
    };
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    (status, text.lines().skip(1).map(|l| l.split(',').filter_map(|x| x.parse().ok()).collect()).collect())
}

#[test]
fn scaled_scenes_are_the_unscaled_scene_at_the_equivalent_rate_and_stress() {
    let (rho, e, sigma) = (2500.0, 70e9, 7e6);
    for s in [4.0f64, 100.0] {
        let cases = [
            ("density", scene(rho * s, e, 1.0, sigma, 1.0), scene(rho, e, 1.0, sigma, s.sqrt())),
            ("stiffness", scene(rho, e / s, 1.0, sigma, 1.0), scene(rho, e, 1.0, sigma * s, s.sqrt())),
            ("size", scene(rho, e, s, sigma, 1.0), scene(rho, e, 1.0, sigma, s)),
        ];
        for (name, scaled, equivalent) in cases {
            let (a, b) = (prepare(parse(&scaled)).unwrap().resolved, prepare(parse(&equivalent)).unwrap().resolved);
            // the dimensionless inputs agree to the rounding of the unit conversions
            for (x, y) in a.stages.iter().zip(&b.stages) {
                for (u, v) in
                    [(x.stress, y.stress), (x.lateral_stress, y.lateral_stress), (x.strain_rate, y.strain_rate)]
                {
                    assert!((u - v).abs() <= 1e-14 * v.abs(), "{name} s={s}: {u} vs {v}");
                }
            }
            // and so do the runs, row by row, to the round-off those conversions leave
            let ((sa, ha), (sb, hb)) =
                (history(&scaled, &format!("{name}{s}a")), history(&equivalent, &format!("{name}{s}b")));
            // both runs complete both stages: the triaxial stage, the thing compared, ran
            assert_eq!((sa.as_str(), sb.as_str()), ("ok", "ok"), "{name} s={s}");
            assert_eq!(ha.len(), hb.len(), "{name} s={s}");
            // (the fastest equivalents reach ε_a = 0.002 within one output interval: their
            // triaxial stage writes its end row only)
            let shear_rows = ha.iter().filter(|r| r[2] == 1.0).count();
            assert!(shear_rows >= 1, "{name} s={s}: no row of the triaxial stage");
            eprintln!("{name} s={s}: {} rows, {shear_rows} of the triaxial stage", ha.len());
            let mut worst = 0.0f64;
            for (ra, rb) in ha.iter().zip(&hb) {
                // columns: step, t, stage, eps_a, eps_v, s11, s22, s33, p, q, q_over_p, ...
                let p = rb[8].abs().max(1e-12);
                for c in [5, 6, 7, 8, 9] {
                    worst = worst.max((ra[c] - rb[c]).abs() / p);
                }
                worst = worst.max((ra[3] - rb[3]).abs()).max((ra[4] - rb[4]).abs());
            }
            assert!(worst < 1e-8, "{name} s={s}: histories differ by {worst:e}");
        }
    }
}
