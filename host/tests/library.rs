//! The host as a library: a scene run through `dimdem::run::run` with no sink returns in memory
//! exactly what `dimdem run` writes for the same scene (the history value for value, the
//! summary key for key, the final packing), and a failed run returns what it computed.

use std::path::{Path, PathBuf};
use std::process::Command;

use dimdem::output::{History, COLUMNS, HEADER};
use dimdem::run::{prepare, run, Silent};
use dimdem::scene::Scene;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn cli_run(scene: &Path, name: &str) -> PathBuf {
    let out = std::env::temp_dir().join(format!("dimdem-library-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_dimdem"))
        .args(["run", &scene.display().to_string(), "--out", &out.display().to_string(), "--quiet"])
        .output()
        .expect("dimdem runs");
    assert!(o.status.code().is_some(), "dimdem run {}: {}", scene.display(), String::from_utf8_lossy(&o.stderr));
    out
}

/// The summary as JSON with its wall time (which no two runs share) taken out.
fn without_wall(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().expect("an object").remove("wall_s").expect("the summary has wall_s");
    v
}

fn compare(scene: &Path, name: &str) {
    let out = cli_run(scene, name);
    let job = prepare(Scene::from_file(scene).unwrap()).unwrap();
    let o = match run(job, &mut [], &mut Silent) {
        Ok(o) => o,
        Err(f) => *f.outcome.expect("a run that stepped returns its outcome"),
    };
    // the history: every column, value for value (bits), and the text the CLI wrote
    let text = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let cli = History::parse(&text).expect("the CLI's history.csv reads back");
    assert_eq!(cli.len(), o.history.len(), "{name}: rows");
    for c in COLUMNS.iter().filter(|&&c| c != "kind") {
        let (a, b) = (cli.column(c).unwrap(), o.history.column(c).unwrap());
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()), "{name}: column {c} differs");
    }
    assert_eq!(cli.kinds(), o.history.kinds(), "{name}: kinds");
    assert_eq!(o.history.to_csv(), text, "{name}: history.csv");
    // the summary, every key but the wall time
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let mem = serde_json::to_value(&o.summary).unwrap();
    assert_eq!(without_wall(file), without_wall(mem), "{name}: summary.json");
    // the final packing
    let packing = std::fs::read_to_string(out.join("final_packing.csv")).unwrap();
    assert_eq!(dimdem::packing::write_csv(&o.final_packing), packing, "{name}: final_packing.csv");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_run_in_memory_is_what_the_command_line_writes() {
    compare(&root().join("tests/vtk/scene.toml"), "triaxial");
}

#[test]
fn a_simple_shear_through_a_flip_in_memory_is_what_the_command_line_writes() {
    compare(&root().join("tests/vtk/shear.toml"), "shear");
}

#[test]
fn a_failed_run_returns_its_history_up_to_the_last_good_step() {
    // the isotropic stage cannot reach its UFR in 300 steps: status "budget", rows kept
    let text = std::fs::read_to_string(root().join("tests/vtk/scene.toml")).unwrap();
    let text = text.replace("ufr_below = 0.05", "ufr_below = 0.05\nmax_steps = 300");
    let dir = std::env::temp_dir().join(format!("dimdem-library-{}-budget-scene", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene_path = dir.join("budget.toml");
    std::fs::write(&scene_path, &text).unwrap();
    let job = prepare(Scene::from_file(&scene_path).unwrap()).unwrap();
    let f = run(job, &mut [], &mut Silent).expect_err("the budget runs out");
    assert_eq!((f.error.status(), f.error.exit_code()), ("budget", 1));
    let o = f.outcome.expect("the outcome up to the last good step");
    assert_eq!(o.summary.status, "budget");
    assert_eq!(o.summary.steps, 300);
    // a row every 50 steps from step 0, and the last at the failure
    let steps = o.history.column("step").unwrap();
    assert_eq!(steps, &[0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0]);
    assert_eq!(o.summary.stages.len(), 1);
    compare(&scene_path, "budget");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_history_columns_are_the_header() {
    assert_eq!(COLUMNS.join(","), HEADER);
    let h = History::parse(&format!("{HEADER}\n")).unwrap();
    assert!(h.is_empty());
    assert_eq!(h.to_csv(), format!("{HEADER}\n"));
    // a row of another shape names its line
    assert_eq!(History::parse(&format!("{HEADER}\n1,2,3\n")), Err(2));
    assert_eq!(History::parse("step,t\n"), Err(1));
}

/// A small scene (64 spheres, isotropic then triaxial to ε_a = 0.02 at Δt̃ = 0.4, ε̇ = 1e-4)
/// with `extra` in its triaxial stage, run in memory.
fn small_triaxial(extra: &str) -> dimdem::run::Outcome {
    let text = format!(
        "units = \"dimensionless\"\n[particles]\ncount = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n\
         [numerics]\ndamping_ratio = 0.2\ndt_over_dt_c = 0.4\noutput_every = 10\n\
         [[stage]]\nkind = \"isotropic\"\nstress = 1e-4\nstrain_rate = 2e-3\nufr_below = 0.05\nmax_steps = 60000\n\
         [[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-4\nuntil_axial_strain = 0.02\n{extra}"
    );
    let job = prepare(Scene::parse(&text, "ramp.toml", PathBuf::new()).unwrap()).unwrap();
    run(job, &mut [], &mut Silent).unwrap_or_else(|f| panic!("{extra}: {}", f.error))
}

#[test]
fn a_ramped_stage_starts_from_rest_and_takes_its_ramp_strain_over_the_rate_longer() {
    // ε_r = 0.005: the ramp takes t_r = 2·ε_r/ε̇ = 100 T0 for a strain of ε_r, so the stage takes
    // ε_r/(ε̇·Δt̃) = 125 steps more (± 2 for the step at which each crosses 0.02); the
    // compression before it is the same, bit for bit; the first shear rows strain the cell by
    // s(x)·ε̇·Δt̃ per step, far less than the abrupt start's ε̇·Δt̃
    let (at_once, ramped) = (small_triaxial(""), small_triaxial("ramp_strain = 0.005\n"));
    let (a, b) = (&at_once.summary.stages, &ramped.summary.stages);
    assert_eq!((a[0].steps, a[0].p.to_bits()), (b[0].steps, b[0].p.to_bits()));
    let extra = b[1].steps as i64 - a[1].steps as i64;
    assert!((extra - 125).abs() <= 2, "{} against {} steps", b[1].steps, a[1].steps);
    let s = serde_json::to_value(&ramped.summary).unwrap();
    assert_eq!(s["inputs"]["dimensionless"]["stages"][1]["ramp_strain"], 0.005);
    // the first shear row after the stage's start row: 10 steps into the ramp
    let first_shear = |o: &dimdem::run::Outcome| {
        let (eps, step) = (o.history.column("eps_a").unwrap(), o.history.column("step").unwrap());
        let kinds = o.history.kinds();
        let k = kinds.iter().position(|k| k == "triaxial").unwrap();
        assert_eq!(step[k + 1] - step[k], 10.0, "rows 10 steps apart");
        eps[k + 1] - eps[k]
    };
    let (da, db) = (first_shear(&at_once), first_shear(&ramped));
    // 10 steps at once: 10·ε̇·Δt̃ = 4e-4; ramped: Σ s((k + ½)·0.4/100)·4e-5 < 1e-6
    assert!((da - 4e-4).abs() < 1e-6 && db > 0.0 && db < 1e-6, "{da} {db}");
}
