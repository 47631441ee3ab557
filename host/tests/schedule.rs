//! How often a run is written changes nothing it computes: every stage kind, run with its rows
//! every 1, 7, 50 or 500 steps and with VTK snapshots every 41 steps, ends at the same step with
//! the same final state (bits) and reports the same peak (bits). End conditions are checked on
//! a schedule of their own, and the peak of a shear stage is tracked at every step.

use std::path::{Path, PathBuf};

use dimdem::output::Files;
use dimdem::run::{prepare, run, Outcome, RunOptions, Silent, Sink};
use dimdem::scene::Scene;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dimdem-schedule-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The run of the scene `text` (relative paths from `dir`), its rows every `every` steps, VTK
/// snapshots every `vtk` steps when given (into `dir/out-…`).
fn outcome(text: &str, dir: &Path, every: u64, vtk: Option<u64>) -> Outcome {
    let text = text.replace("output_every = 50", &format!("output_every = {every}"));
    let scene = Scene::parse(&text, "s.toml", dir.to_path_buf()).expect("the scene reads");
    let job = prepare(scene).expect("the scene prepares");
    let mut files = vtk.map(|k| {
        let out = dir.join(format!("out-{every}-{k}"));
        Files::create(&RunOptions { vtk_every: Some(k), ..RunOptions::quiet(out) }, &job).unwrap()
    });
    let mut sinks: Vec<&mut dyn Sink> = files.iter_mut().map(|f| f as &mut dyn Sink).collect();
    match run(job, &mut sinks, &mut Silent) {
        Ok(o) => o,
        Err(f) => panic!("the run failed: {}", f.error),
    }
}

/// What must not depend on the schedule: the steps, every particle's state (CSV), the peaks'
/// bits (q/p of axial shear, τ/σ_n of simple shear), the bits of each stage's largest
/// departure of a held stress.
type Computed = (u64, String, [Option<[u64; 2]>; 2], Vec<Option<u64>>);

/// What `o` computed ([`Computed`]).
fn computed(o: &Outcome) -> Computed {
    let s = &o.summary;
    let bits = |v: Option<f64>, at: Option<f64>| v.map(|p| [p.to_bits(), at.unwrap_or(f64::NAN).to_bits()]);
    let peaks = [bits(s.peak_q_over_p, s.eps_a_at_peak), bits(s.peak_tau_over_sigma_n, s.gamma_at_peak)];
    let drift = s.stages.iter().map(|st| st.held_stress_drift.map(f64::to_bits)).collect();
    (s.steps, dimdem::packing::write_csv(&o.final_packing), peaks, drift)
}

/// Collects a run's warnings.
#[derive(Default)]
struct Warnings(Vec<String>);

impl dimdem::run::Reporter for Warnings {
    fn warning(&mut self, message: &str) {
        self.0.push(message.to_string());
    }
}

#[test]
fn a_held_stress_the_servo_cannot_keep_is_reported_and_warned_about() {
    // a drained cyclic triaxial stage holds its lateral stress only as well as the servo follows
    // the reversals: at I ≈ 2e-2 it swings beyond the warning's 5 %; at a hundredth of
    // the rate it stays within it (the servo's lag falls with the rate)
    let d = tmp("held");
    let small = std::fs::read_to_string(root().join("tests/vtk/scene.toml")).unwrap();
    let head = &small[..small.find("[[stage]]\nkind = \"triaxial\"").unwrap()];
    let cyclic = |rate: &str| {
        format!("{head}[[stage]]\nkind = \"triaxial\"\nlateral_stress = 1e-4\nstrain_rate = {rate}\ncycles = 1\namplitude = 0.002\n")
    };
    let mut drift = Vec::new();
    for rate in ["2e-4", "2e-6"] {
        let scene = Scene::parse(&cyclic(rate), "s.toml", d.clone()).unwrap();
        let mut w = Warnings::default();
        let o = run(prepare(scene).unwrap(), &mut [], &mut w).unwrap_or_else(|f| panic!("{}", f.error));
        let held = o.summary.stages.iter().map(|st| st.held_stress_drift).collect::<Vec<_>>();
        // the isotropic stage holds nothing it reports (it drives its stress from afar)
        assert_eq!(held[0], None, "{rate}");
        let x = held[1].unwrap_or_else(|| panic!("{rate}: the triaxial stage reports no held_stress_drift"));
        let warned = w.0.iter().find(|m| m.contains("stage 2 (triaxial): the held lateral_stress"));
        drift.push((x, warned.cloned()));
    }
    let limit = dimdem::held::HELD_DRIFT_WARNING;
    assert!(drift[0].0 > limit && drift[0].1.is_some(), "fast: {drift:?}");
    // (the servo's lag at the reversals grows with the rate: 11 % against 0.8 % when seen)
    assert!(drift[0].0 > 4.0 * drift[1].0, "{drift:?}");
    assert!(drift[1].0 < limit && drift[1].1.is_none(), "slow: {drift:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn how_often_a_run_is_written_changes_nothing_it_computes() {
    let d = tmp("kinds");
    let small = std::fs::read_to_string(root().join("tests/vtk/scene.toml")).unwrap();
    let at = small.find("[[stage]]\nkind = \"triaxial\"").unwrap();
    let (head, triaxial) = small.split_at(at);
    // the isotropic stage's packing, which every shear stage below starts from
    let consolidated = outcome(head, &d, 50, None);
    std::fs::write(d.join("p.csv"), dimdem::packing::write_csv(&consolidated.final_packing)).unwrap();
    let from_packing = head
        .split("[[stage]]")
        .next()
        .unwrap()
        .replace("count = 125\nradius_min = 0.5\nradius_max = 0.75\nseed = 7\n", "packing = \"p.csv\"\n");
    assert!(from_packing.contains("packing = \"p.csv\""));
    let stages = [
        ("isotropic then relax", format!("{head}[[stage]]\nkind = \"relax\"\nmax_steps = 3000\n")),
        ("triaxial", format!("{from_packing}{}", triaxial.replace("strain_rate", "lateral_stress = 1e-4\nstrain_rate"))),
        (
            "cyclic triaxial",
            format!("{from_packing}[[stage]]\nkind = \"triaxial\"\nlateral_stress = 1e-4\nstrain_rate = 2e-4\ncycles = 1\namplitude = 0.002\n"),
        ),
        (
            "constant volume",
            format!("{from_packing}[[stage]]\nkind = \"constant_volume\"\nstrain_rate = 1e-4\nuntil_axial_strain = 0.005\n"),
        ),
        (
            "oedometric",
            format!("{from_packing}[[stage]]\nkind = \"oedometric\"\nstrain_rate = 1e-4\nuntil_axial_strain = 0.005\n"),
        ),
        (
            "constant p",
            format!("{from_packing}[[stage]]\nkind = \"constant_p\"\nmean_stress = 1e-4\nstrain_rate = 1e-4\nuntil_axial_strain = 0.005\n"),
        ),
        (
            "true triaxial",
            format!("{from_packing}[[stage]]\nkind = \"true_triaxial\"\nmean_stress = 1e-4\nb = 0.5\nstrain_rate = 1e-4\nuntil_axial_strain = 0.005\n"),
        ),
        (
            "simple shear",
            format!("{from_packing}[[stage]]\nkind = \"simple_shear\"\nshear_rate = 1e-3\nnormal_stress = 1e-4\nuntil_shear_strain = 0.02\n"),
        ),
        (
            "cyclic simple shear",
            format!("{from_packing}[[stage]]\nkind = \"simple_shear\"\nconstant_volume = true\nshear_rate = -2e-4\ncycles = 1\namplitude = 0.003\n"),
        ),
        (
            "deformation",
            format!("{from_packing}[[stage]]\nkind = \"deformation\"\nvelocity_gradient = [[0.0, 1e-3, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\nstress = {{ yy = 1e-4 }}\nduration = 10.0\n"),
        ),
    ];
    for (what, text) in &stages {
        let started = std::time::Instant::now();
        let reference = computed(&outcome(text, &d, 50, None));
        assert!(reference.0 > 0, "{what}: no step taken");
        for (every, vtk) in [(1, None), (7, None), (500, None), (50, Some(41))] {
            let got = computed(&outcome(text, &d, every, vtk));
            assert!(
                got.0 == reference.0,
                "{what}, output_every {every}, vtk {vtk:?}: {} steps against {}",
                got.0,
                reference.0
            );
            assert!(got.1 == reference.1, "{what}, output_every {every}, vtk {vtk:?}: another final state");
            assert!(
                got.2 == reference.2,
                "{what}, output_every {every}, vtk {vtk:?}: peak {:?} against {:?}",
                got.2,
                reference.2
            );
        }
        eprintln!(
            "{what}: {} steps, the same at every schedule ({:.1} s)",
            reference.0,
            started.elapsed().as_secs_f64()
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
