//! The `dimdem` command line as a user runs it: each subcommand, each class of bad input,
//! failures that keep their outputs, and checkpoint/resume bit identity.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dimdem(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dimdem")).args(args).current_dir(dir).output().expect("dimdem runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dimdem-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The `checkpoint-STEP.bin` files of an output directory, in step order.
fn checkpoints(dir: &Path) -> Vec<PathBuf> {
    let mut cks: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("checkpoint-"))
        .collect();
    cks.sort();
    cks
}

/// A small scene: 64 spheres, isotropic to 1e-4, a short triaxial stage.
const SMALL: &str = r#"units = "dimensionless"
[material]
poisson = 0.3
friction = 0.5
[particles]
count = 64
radius_min = 0.5
radius_max = 0.75
seed = 5
[numerics]
damping_ratio = 0.2
dt_over_dt_c = 0.4
output_every = 50
[[stage]]
kind = "isotropic"
stress = 1e-4
strain_rate = 2e-3
ufr_below = 0.05
max_steps = 60000
[[stage]]
kind = "triaxial"
strain_rate = 1e-4
until_axial_strain = 0.02
"#;

/// A scene drawn from a sieve curve: summary.json reports the characteristic sizes of the
/// spheres drawn (on the curve's own sizes), and a count too small for the coarse end is warned
/// about with the count that would do.
#[test]
fn a_gradation_scene_reports_its_characteristic_sizes_and_warns_of_a_thin_coarse_end() {
    let d = tmp("gradation");
    let scene = SMALL
        .replace(
            "count = 64\nradius_min = 0.5\nradius_max = 0.75",
            "count = 600\ndistribution = \"gradation\"\nsizes = [1.0, 1.5, 2.5]\npassing = [0, 40, 100]",
        )
        .replace("until_axial_strain = 0.02", "until_axial_strain = 0.002");
    std::fs::write(d.join("s.toml"), &scene).unwrap();
    let o = dimdem(&["run", "s.toml", "--out", "res", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("res/summary.json")).unwrap()).unwrap();
    let g = &s["gradation"];
    let (d10, d30, d50, d60) = (
        g["d10"].as_f64().unwrap(),
        g["d30"].as_f64().unwrap(),
        g["d50"].as_f64().unwrap(),
        g["d60"].as_f64().unwrap(),
    );
    assert!(1.0 <= d10 && d10 <= d30 && d30 <= d50 && d50 <= d60 && d60 <= 2.5, "{g}");
    assert!((g["cu"].as_f64().unwrap() - d60 / d10).abs() < 1e-12);
    let warned = |s: &serde_json::Value| {
        s["warnings"].as_array().unwrap().iter().any(|w| w.as_str().unwrap().contains("coarser than D90"))
    };
    assert!(!warned(&s), "600 spheres represent a narrow curve: {}", s["warnings"]);
    // a curve over a ratio of 20: 5,000 spheres leave its coarse end thin
    let o = dimdem(
        &[
            "pack",
            "--count",
            "5000",
            "--distribution",
            "gradation",
            "--sizes",
            "1,4,20",
            "--passing",
            "0,30,100",
            "--out",
            "w.csv",
        ],
        &d,
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("D10=") && err.contains("Cu="), "{err}");
    assert!(err.contains("coarser than D90") && err.contains("spheres would give it 10"), "{err}");
}

#[test]
fn run_writes_the_three_outputs() {
    let d = tmp("run");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = dimdem(&["run", "s.toml", "--out", "res", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let hist = std::fs::read_to_string(d.join("res/history.csv")).unwrap();
    let header = hist.lines().next().unwrap();
    for col in ["step", "t", "eps_a", "eps_v", "s11", "s22", "s33", "p", "q", "q_over_p", "ufr", "z", "ke"] {
        assert!(header.split(',').any(|c| c == col), "column {col} missing from {header}");
    }
    assert!(hist.lines().count() > 10);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("res/summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "ok");
    for k in ["steps", "wall_s", "dt_over_dt_c", "peak_q_over_p", "eps_a_at_peak", "final", "inputs"] {
        assert!(!s[k].is_null(), "summary key {k}");
    }
    assert!(s["inputs"]["physical"].is_null(), "a dimensionless scene has no physical inputs");
    assert!(s["final"]["eps_a"].as_f64().unwrap() >= 0.02);
    let svg = std::fs::read_to_string(d.join("res/stress_strain.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("q/p"));
}

#[test]
fn units_prints_text_and_json() {
    let d = tmp("units");
    let args = [
        "units",
        "--density",
        "2500",
        "--youngs",
        "70e9",
        "--r-min",
        "0.5e-3",
        "--strain-rate",
        "50",
        "--stress",
        "7e6",
        "--xi",
        "0.1",
        "--strain",
        "0.1",
    ];
    let o = dimdem(&args, &d);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("T0") && text.contains("inertial number"));
    let mut a = args.to_vec();
    a.push("--json");
    let o = dimdem(&a, &d);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "t0_s",
        "dt_c_s",
        "dt_c_dimensionless",
        "strain_rate_dimensionless",
        "alpha_dimensionless",
        "xi",
        "stress_dimensionless",
        "inertial_number",
        "steps_to_strain",
    ] {
        assert!(v[k].is_number(), "{k}");
    }
    // T0 = 1e-3·√(2500/7e10)
    let t0 = 1e-3 * (2500.0f64 / 70e9).sqrt();
    assert!((v["t0_s"].as_f64().unwrap() - t0).abs() < 1e-15 * t0 * 10.0);
}

#[test]
fn scale_reports_and_runs() {
    let d = tmp("scale");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = dimdem(&["scale", "--density", "4", "s.toml"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("speed-up: 2.000000"));
    let o = dimdem(&["scale", "--size", "2", "s.toml", "--run", "--out", "sc"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("measured: steps"), "{out}");
    assert!(d.join("sc/scaling.svg").exists());
    let o = dimdem(&["scale", "s.toml"], &d);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn pack_then_run_from_the_packing() {
    let d = tmp("pack");
    let o = dimdem(&["pack", "--count", "64", "--seed", "3", "--out", "p.csv"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    // a very dilute packing is a large cell, not a large grid: it is written at once
    let o = dimdem(&["pack", "--count", "100", "--solid-fraction", "1e-9", "--out", "dilute.csv"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(d.join("p.csv")).unwrap();
    assert!(csv.starts_with("# cell "));
    assert_eq!(csv.lines().count(), 66);
    let scene = SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"p.csv\"\n");
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let o = dimdem(&["run", "s.toml", "--out", "r", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    // the same spheres as a Yade text export, the cell from the scene
    let cell: Vec<&str> = csv.lines().next().unwrap().split_whitespace().skip(2).collect();
    let yade: String = csv.lines().skip(2).map(|l| l.split(',').take(4).collect::<Vec<_>>().join(" ") + "\n").collect();
    std::fs::write(d.join("p.txt"), format!("# x y z r\n{yade}")).unwrap();
    let scene = SMALL.replace(
        "count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n",
        &format!("packing = \"p.txt\"\ncell = [{}, {}, {}]\n", cell[0], cell[1], cell[2]),
    );
    std::fs::write(d.join("y.toml"), scene).unwrap();
    let o = dimdem(&["run", "y.toml", "--out", "ry", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(d.join("r/history.csv")).unwrap(),
        std::fs::read_to_string(d.join("ry/history.csv")).unwrap(),
        "the CSV and the Yade file hold the same spheres"
    );
}

/// A stage's own ξ overrides `[numerics]` for that stage only, and `damp_rotations` reaches
/// the kernel: the summary reports both, and each changes the run.
#[test]
fn damping_per_stage_and_damp_rotations() {
    let d = tmp("damping");
    let shear_xi = SMALL.replace("until_axial_strain = 0.02", "until_axial_strain = 0.02\ndamping_ratio = 0.0");
    let rot = SMALL.replace("output_every = 50", "output_every = 50\ndamp_rotations = true");
    let local = SMALL.replace("until_axial_strain = 0.02", "until_axial_strain = 0.02\nlocal_damping = 0.2");
    let mut hist = Vec::new();
    for (name, scene) in [("base", SMALL.to_string()), ("shear_xi", shear_xi), ("rot", rot), ("local", local)] {
        std::fs::write(d.join(format!("{name}.toml")), &scene).unwrap();
        let o = dimdem(&["run", &format!("{name}.toml"), "--out", name, "--quiet"], &d);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join(name).join("summary.json")).unwrap()).unwrap();
        let st = &s["inputs"]["dimensionless"]["stages"];
        let rotations = s["inputs"]["dimensionless"]["damp_rotations"].as_bool().unwrap();
        let xis = (st[0]["damping_ratio"].as_f64().unwrap(), st[1]["damping_ratio"].as_f64().unwrap());
        let locals = (st[0]["local_damping"].as_f64().unwrap(), st[1]["local_damping"].as_f64().unwrap());
        assert_eq!(s["inputs"]["dimensionless"]["local_damping"], 0.0, "{name}");
        match name {
            "base" => assert_eq!((xis, rotations, locals), ((0.2, 0.2), false, (0.0, 0.0))),
            "shear_xi" => assert_eq!((xis, rotations, locals), ((0.2, 0.0), false, (0.0, 0.0))),
            "rot" => assert_eq!((xis, rotations, locals), ((0.2, 0.2), true, (0.0, 0.0))),
            _ => assert_eq!((xis, rotations, locals), ((0.2, 0.2), false, (0.0, 0.2))),
        }
        hist.push(std::fs::read_to_string(d.join(name).join("history.csv")).unwrap());
    }
    // the stage's ξ changes nothing before its stage starts, and changes the shear; the spins'
    // damping changes the compression already
    fn isotropic(h: &str) -> Vec<&str> {
        h.lines().filter(|l| l.split(',').nth(3) == Some("isotropic")).collect()
    }
    assert_eq!(isotropic(&hist[0]), isotropic(&hist[1]));
    assert_ne!(hist[0], hist[1]);
    assert_ne!(isotropic(&hist[0]), isotropic(&hist[2]));
    // so does the stage's local damping
    assert_eq!(isotropic(&hist[0]), isotropic(&hist[3]));
    assert_ne!(hist[0], hist[3]);
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    let d = tmp("bad");
    std::fs::write(d.join("p.csv"), "# cell 4 4 4\nx,y,z,r\n1,1,1,0.5\n1.2,1,1,0.5\n").unwrap();
    std::fs::write(d.join("noc.txt"), "1 1 1 0.5\n").unwrap();
    std::fs::write(d.join("huge.csv"), "# cell 1e300 10 10\n1,1,1,0.5\n5,5,5,0.5\n").unwrap();
    std::fs::write(d.join("far.csv"), "# cell 10 10 10\n1e300,1,1,0.5\n5,5,5,0.5\n").unwrap();
    std::fs::write(d.join("two.csv"), "# cell 10 10 10\n# cell 10 10 10\n1,1,1,0.5\n").unwrap();
    let cases: Vec<(String, &str)> = vec![
        (SMALL.replace("radius_min = 0.5", "radius_min = -0.5"), "s.toml:7: [particles] `radius_min`"),
        (SMALL.replace("poisson = 0.3", "poisson = 0.7"), "s.toml:3: [material] `poisson`"),
        (SMALL.replace("[material]", "[material]\ndensity = 0.0"), "`density` has no meaning"),
        (SMALL.replace("dt_over_dt_c = 0.4", "dt_over_dt_c = 1.5"), "stability bound"),
        (
            SMALL.replace("count = 64", "count = 200000"),
            "s.toml:6: [particles] `count` = 200000: exceeds the largest capacity",
        ),
        (
            SMALL.replace("strain_rate = 2e-3", "strain_rate = 1e9"),
            "s.toml:17: [[stage]] #1 `strain_rate` = 1000000000 per T0: moves the cell by",
        ),
        (SMALL.replace("seed = 5", "seed = 5\nbogus = 1"), "unknown field `bogus`"),
        (SMALL.replace("kind = \"triaxial\"", "kind = \"shear\""), "unknown variant `shear`"),
        (
            SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"p.csv\"\n"),
            "overlap by",
        ),
        (
            SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"noc.txt\"\n"),
            "give `cell = [lx, ly, lz]`",
        ),
        (
            SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"missing.csv\"\n"),
            "missing.csv: cannot read",
        ),
        ("units = \n".to_string(), "s.toml:1:"),
        // sizes a run cannot hold or mean, refused before anything is generated or allocated
        (SMALL.replace("count = 64", "count = 1000000000000"), "`count` = 1000000000000: exceeds the largest capacity"),
        (
            SMALL.replace("count = 64", "count = 5"),
            "s.toml:6: [particles] `count` = 5: too few spheres for a periodic cell",
        ),
        // enough for the densest cube, too few once the servo's anisotropy and the shear's
        // strain narrow it (these failed mid-run: the default radii at 20 to 28 spheres to
        // eps_a = 0.1, and a sieve curve of size ratio 20 at 1,500 spheres)
        (
            SMALL.replace("count = 64", "count = 22").replace("until_axial_strain = 0.02", "until_axial_strain = 0.1"),
            "s.toml:6: [particles] `count` = 22: too few spheres for this scene: compressed to a solid fraction of 0.65, with the servo's anisotropy 0.9 and the stages' strains, the cell's narrowest width would come to 2.",
        ),
        (
            SMALL.replace("count = 64", "count = 28").replace("until_axial_strain = 0.02", "until_axial_strain = 0.1"),
            ", by the end of stage 2 (triaxial), below the minimum-image limit",
        ),
        (
            SMALL.replace(
                "count = 64\nradius_min = 0.5\nradius_max = 0.75\n",
                "count = 1500\ndistribution = \"gradation\"\nsizes = [1, 2, 5, 10, 20]\npassing = [0, 5, 20, 60, 100]\n",
            ),
            "`count` = 1500: too few spheres for this scene",
        ),
        (
            SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"huge.csv\"\n"),
            "huge.csv: the cell's side x = 1e300 is more than 1000000 sphere diameters",
        ),
        (
            SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"far.csv\"\n"),
            "far.csv: sphere 1 (from 1): x = 1e300 lies more than 1000 cells outside the cell",
        ),
        (
            SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"two.csv\"\n"),
            "two.csv:2: a second `# cell` line",
        ),
        (
            SMALL.replace(
                "count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n",
                "packing = \"p.csv\"\ncell = [5.0, 5.0, 5.0]\n",
            ),
            "[particles] `cell` cannot be combined with a packing that states its own `# cell` line",
        ),
        (
            SMALL.replace(
                "count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n",
                "packing = \"p.csv\"\nseed = 5\n",
            ),
            "[particles] `seed` cannot be combined with `packing`",
        ),
        (
            SMALL
                .replace("radius_max = 0.75", "distribution = \"discrete\"\nradii = [0.5, 12.5]")
                .replace("radius_min = 0.5\n", ""),
            "[particles] `radii` gives a size ratio R_max/R_min = 25",
        ),
        (
            SMALL.replace("max_steps = 60000", "max_steps = 60000\nservo_max_rate = 1e-3"),
            "unknown field `servo_max_rate`",
        ),
        (
            SMALL.replace("until_axial_strain = 0.02", "until_axial_strain = 0.02\nufr_below = 0.01"),
            "unknown field `ufr_below`",
        ),
        (
            SMALL.replace("until_axial_strain = 0.02", "until_axial_strain = 0.02\ndamping_ratio = -0.05"),
            "s.toml:24: [[stage]] #2 `damping_ratio` = -0.05: allowed a finite damping ratio >= 0",
        ),
        (SMALL.replace("output_every = 50", "output_every = 50\ndamp_rotations = 1"), "damp_rotations"),
    ];
    for (scene, want) in cases {
        std::fs::write(d.join("s.toml"), &scene).unwrap();
        let o = dimdem(&["run", "s.toml", "--out", "o", "--quiet"], &d);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{want}: {e}");
        assert!(e.contains(want), "{e:?} should contain {want:?}");
        assert_eq!(e.trim_end().lines().count(), 1, "one line: {e:?}");
        assert!(!e.contains("panicked") && !e.contains("backtrace"));
    }
    std::fs::write(d.join("ok.toml"), SMALL).unwrap();
    // (a negative number is read as a value and judged by its range, not taken for a flag)
    for (args, want) in [
        (vec!["compare", "ok.toml", "missing.toml"], "missing.toml: cannot read"),
        (vec!["sweep", "ok.toml", "--jobs", "0"], "--jobs"),
        (vec!["sweep", "ok.toml", "--replicas", "0"], "--replicas"),
        (vec!["advise", "ok.toml", "--tolerance", "-1"], "--tolerance = -1: must be a finite number > 0"),
        (vec!["advise", "ok.toml", "--from", "nowhere"], "nowhere/scene.toml: cannot read"),
        (vec!["sweep", "ok.toml", "--out", "ok.toml"], "ok.toml: cannot write"),
        (vec!["run", "ok.toml", "--out", "ok.toml", "--quiet"], "ok.toml: cannot write"),
        (vec!["bench", "--n", "0"], "--n"),
        (vec!["sweep", "--knobs", "damping_ratio,bogus"], "--knobs = bogus: not a knob; allowed"),
        (vec!["bench", "--n", "1000000000"], "--n"),
        (vec!["units", "--density", "-1", "--youngs", "1", "--r-min", "1"], "--density = -1: must be"),
        (vec!["units", "--density", "abc", "--youngs", "1", "--r-min", "1"], "'abc'"),
        (vec!["units", "--density", "1", "--youngs", "1", "--r-min", "1", "--poisson", "-1"], "-1 < poisson"),
        (
            vec!["units", "--density", "1", "--youngs", "1", "--r-min", "1", "--strain-rate", "1", "--strain", "nan"],
            "--strain = NaN",
        ),
        (vec!["pack", "--count", "10", "--radius-min", "0.5", "--radius-max", "10.5"], "--radius-max"),
        (vec!["pack", "--count", "10", "--radius-min", "-0.5"], "--radius-min"),
        (vec!["pack", "--count", "100", "--distribution", "gradation"], "--sizes is required"),
        (
            vec!["pack", "--count", "100", "--distribution", "gradation", "--sizes", "1,2", "--passing", "10,100"],
            "--passing must start at 0",
        ),
        (
            vec![
                "pack",
                "--count",
                "100",
                "--distribution",
                "gradation",
                "--sizes",
                "1,2",
                "--passing",
                "0,100",
                "--radius-min",
                "1",
            ],
            "--radius-min has no meaning with distribution = \"gradation\"",
        ),
        (vec!["bench", "--size-ratio", "25"], "a size ratio in [1, 20]"),
        (vec!["bench", "--size-ratio", "4", "--fines", "1.5"], "a fraction in [0, 1]"),
        (vec!["pack", "--count", "5"], "--count = 5: too few spheres for a periodic cell"),
        (vec!["pack", "--count", "10", "--solid-fraction", "1e-9"], "--count = 10: too few spheres"),
        (vec!["pack", "--count", "1000000000000"], "--count = 1000000000000: exceeds the largest capacity"),
        (vec!["pack", "--count", "40", "--radii", "0.5,0.6"], "--radii has no meaning with distribution = \"uniform\""),
        (vec!["run", "nope.toml"], "nope.toml"),
        (vec!["bench", "--isa", "sse9"], "sse9"),
        (vec!["frobnicate"], "frobnicate"),
        // a missing required argument is named on the error's line
        (vec!["pack"], "the following required arguments were not provided: --count <COUNT>"),
        (vec!["units"], "--density <DENSITY>"),
        (
            vec!["units", "--density", "1", "--youngs", "1", "--r-min", "1", "--strain-rate", "0"],
            "--strain-rate = 0: must be a finite number other than 0",
        ),
    ] {
        let o = dimdem(&args, &d);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: {e}");
        assert!(e.contains(want), "{args:?}: {e:?} should contain {want:?}");
    }
    // compare reads every scene before it runs any: nothing ran for the first one
    assert!(!d.join("out/compare").exists(), "compare ran a scene before finding the missing one");
    // a negative Poisson ratio is allowed (auxetic materials): `--poisson -0.2` is a value
    let o = dimdem(&["units", "--density", "1", "--youngs", "1", "--r-min", "1", "--poisson", "-0.2"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    // and so is a negative strain rate (extension)
    let o = dimdem(&["units", "--density", "1", "--youngs", "1", "--r-min", "1", "--strain-rate", "-5"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_failed_run_keeps_its_outputs_and_exits_1() {
    let d = tmp("fail");
    std::fs::write(d.join("s.toml"), SMALL.replace("max_steps = 60000", "max_steps = 300")).unwrap();
    let o = dimdem(&["run", "s.toml", "--out", "o", "--quiet"], &d);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("did not reach"));
    let hist = std::fs::read_to_string(d.join("o/history.csv")).unwrap();
    assert_eq!(
        hist.lines().count(),
        1 + 1 + 300 / 50,
        "header, start row, every 50 steps (the end row is the last of them)"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "budget");
    assert!(s["error"].as_str().unwrap().contains("max_steps = 300"), "{}", s["error"]);
    assert_eq!(s["steps"], 300);
}

#[test]
fn resume_from_a_checkpoint_is_bit_identical() {
    let d = tmp("resume");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let args = ["run", "s.toml", "--out", "full", "--quiet", "--checkpoint-every", "700", "--keep-checkpoints", "1000"];
    let o = dimdem(&args, &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let cks = checkpoints(&d.join("full"));
    assert!(cks.len() >= 2, "{cks:?}");
    let full = std::fs::read_to_string(d.join("full/history.csv")).unwrap();
    // one checkpoint in the isotropic stage, the last one wherever it fell
    for ck in [&cks[0], cks.last().unwrap()] {
        let out = format!("res-{}", ck.file_name().unwrap().to_string_lossy());
        let o = dimdem(&["run", "--resume", ck.to_str().unwrap(), "--out", &out, "--quiet"], &d);
        assert!(o.status.success(), "{}", stderr(&o));
        let resumed = std::fs::read_to_string(d.join(&out).join("history.csv")).unwrap();
        assert_eq!(resumed, full, "resumed from {}", ck.display());
    }
    let o = dimdem(&["run", "--resume", "s.toml"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a dimdem checkpoint"));
    // the history is stored once, in history.csv: a checkpoint is the same size early and
    // late in the run (its kernel state apart), and it is refused when the rows it continues
    // are gone or changed
    let (first, last) =
        (std::fs::metadata(&cks[0]).unwrap().len(), std::fs::metadata(cks.last().unwrap()).unwrap().len());
    assert!(last < first + first / 4, "checkpoint grew from {first} to {last} bytes");
    std::fs::copy(d.join("full/history.csv"), d.join("history.bak")).unwrap();
    for (damage, want) in [("x", "changed since the checkpoint"), ("", "shorter than at the checkpoint")] {
        std::fs::write(
            d.join("full/history.csv"),
            if damage.is_empty() { "step\n".to_string() } else { full.replacen('0', damage, 1) },
        )
        .unwrap();
        let o = dimdem(&["run", "--resume", cks[0].to_str().unwrap(), "--out", "bad", "--quiet"], &d);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(want), "{}", stderr(&o));
    }
    std::fs::remove_file(d.join("full/history.csv")).unwrap();
    let o = dimdem(&["run", "--resume", cks[0].to_str().unwrap(), "--out", "bad", "--quiet"], &d);
    assert!(stderr(&o).contains("history.csv: cannot read"), "{}", stderr(&o));
    // a history that never ends is read only as far as the checkpoint's length (all of it
    // would not fit in memory)
    std::os::unix::fs::symlink("/dev/zero", d.join("full/history.csv")).unwrap();
    let o = dimdem(&["run", "--resume", cks[0].to_str().unwrap(), "--out", "bad", "--quiet"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("changed since the checkpoint"), "{}", stderr(&o));
}

#[test]
fn only_the_newest_checkpoints_are_kept() {
    let d = tmp("keep");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    for (keep, want) in [(None, 3), (Some("1"), 1), (Some("5"), 5)] {
        let out = format!("k{}", keep.unwrap_or("default"));
        let mut args = vec!["run", "s.toml", "--out", &out, "--quiet", "--checkpoint-every", "500"];
        if let Some(k) = keep {
            args.extend(["--keep-checkpoints", k]);
        }
        let o = dimdem(&args, &d);
        assert!(o.status.success(), "{}", stderr(&o));
        let cks = checkpoints(&d.join(&out));
        assert_eq!(cks.len(), want, "{keep:?}: {cks:?}");
        // the newest: the last multiple of 500 before the run's end
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join(&out).join("summary.json")).unwrap()).unwrap();
        let last = s["steps"].as_u64().unwrap() / 500 * 500;
        assert!(cks.last().unwrap().ends_with(format!("checkpoint-{last:09}.bin")), "{cks:?}");
    }
    let o = dimdem(&["run", "s.toml", "--keep-checkpoints", "0"], &d);
    assert_eq!(o.status.code(), Some(2));
}

/// `summary.json` of a run without its wall time (the one thing a resumed run may differ in).
fn summary_without_wall_time(path: &Path) -> serde_json::Value {
    let mut s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    s.as_object_mut().unwrap().remove("wall_s");
    s
}

/// Runs `scene` whole and with checkpoints, resumes from every checkpoint that `pick` keeps,
/// and asserts that each continuation's history.csv and summary.json (wall time apart) are
/// those of the uninterrupted run, byte for byte, and so are its chart and final packing.
fn assert_every_resume_is_identical(d: &Path, scene: &str, every: u64, pick: impl Fn(&[PathBuf]) -> Vec<PathBuf>) {
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let o = dimdem(&["run", "s.toml", "--out", "full", "--quiet"], d);
    assert!(o.status.success(), "{}", stderr(&o));
    let every = every.to_string();
    let args = ["run", "s.toml", "--out", "ck", "--quiet", "--checkpoint-every", &every, "--keep-checkpoints", "1000"];
    let o = dimdem(&args, d);
    assert!(o.status.success(), "{}", stderr(&o));
    let full = std::fs::read_to_string(d.join("full/history.csv")).unwrap();
    assert_eq!(std::fs::read_to_string(d.join("ck/history.csv")).unwrap(), full, "checkpoints change nothing");
    let cks = pick(&checkpoints(&d.join("ck")));
    assert!(!cks.is_empty());
    for ck in cks {
        let out = format!("res-{}", ck.file_name().unwrap().to_string_lossy());
        let o = dimdem(&["run", "--resume", ck.to_str().unwrap(), "--out", &out, "--quiet"], d);
        assert!(o.status.success(), "{}: {}", ck.display(), stderr(&o));
        let resumed = std::fs::read_to_string(d.join(&out).join("history.csv")).unwrap();
        assert!(resumed == full, "history.csv resumed from {} differs", ck.display());
        for file in ["stress_strain.svg", "stress_path.svg", "final_packing.csv"] {
            let (a, b) =
                (std::fs::read(d.join(&out).join(file)).unwrap(), std::fs::read(d.join("full").join(file)).unwrap());
            assert!(a == b, "{file} resumed from {} differs", ck.display());
        }
        assert_eq!(
            summary_without_wall_time(&d.join(&out).join("summary.json")),
            summary_without_wall_time(&d.join("full/summary.json")),
            "summary.json resumed from {}",
            ck.display()
        );
    }
}

/// The stage (0-based) a history row at `step` belongs to.
fn stage_at(hist: &str, step: u64) -> usize {
    let rows: Vec<Vec<&str>> = hist.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let row = rows.iter().rev().find(|r| r[0].parse::<u64>().unwrap() <= step).unwrap();
    row[2].parse().unwrap()
}

#[test]
fn resume_of_an_si_scene_with_a_packing_file_is_bit_identical() {
    // the defect: L0 stayed at a provisional 1 m and Δt̃ was taken for R̃_min = 0.5 on resume
    let d = tmp("resume-si");
    let o = dimdem(&["pack", "--count", "64", "--seed", "3", "--out", "p.csv"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    // the same spheres in metres (radii 0.5–0.75 mm)
    let csv = std::fs::read_to_string(d.join("p.csv")).unwrap();
    let metres: String = csv
        .lines()
        .map(|l| {
            let scaled = |xs: &mut dyn Iterator<Item = &str>| {
                xs.map(|x| format!("{:e}", x.trim().parse::<f64>().unwrap() * 1e-3)).collect::<Vec<_>>()
            };
            if let Some(rest) = l.strip_prefix("# cell ") {
                format!("# cell {}\n", scaled(&mut rest.split_whitespace()).join(" "))
            } else if l.starts_with(|c: char| c.is_ascii_alphabetic()) {
                format!("{l}\n")
            } else {
                let v: Vec<&str> = l.split(',').collect();
                let mut out = scaled(&mut v[..4].iter().copied());
                out.extend(v[4..].iter().map(|x| x.to_string()));
                format!("{}\n", out.join(","))
            }
        })
        .collect();
    std::fs::write(d.join("p.csv"), metres).unwrap();
    let scene = r#"units = "si"
[material]
density = 2500.0
youngs_modulus = 70e9
poisson = 0.3
friction = 0.5
[particles]
packing = "p.csv"
[numerics]
damping_ratio = 0.1
dt_over_dt_c = 0.3
output_every = 50
[[stage]]
kind = "isotropic"
stress = 7e6
strain_rate = 5291.5
ufr_below = 0.05
[[stage]]
kind = "triaxial"
strain_rate = 529.15
until_axial_strain = 0.01
"#;
    assert_every_resume_is_identical(&d, scene, 1500, |c| vec![c[0].clone(), c[c.len() - 1].clone()]);
    // L0 is twice the packing's smallest radius, and Δt̃ = 0.3·2·R̃_min = 0.3·L0/L0
    let r_min = std::fs::read_to_string(d.join("p.csv"))
        .unwrap()
        .lines()
        .skip(2)
        .map(|l| l.split(',').nth(3).unwrap().parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("full/summary.json")).unwrap()).unwrap();
    let l0 = s["inputs"]["physical"]["l0_m"].as_f64().unwrap();
    assert!((l0 - 2.0 * r_min).abs() < 1e-15, "L0 = {l0}, 2 R_min of the packing = {}", 2.0 * r_min);
    assert!((s["dt"].as_f64().unwrap() - 0.3).abs() < 1e-15, "dt = {}", s["dt"]);
}

#[test]
fn resume_with_radius_min_other_than_one_half_is_bit_identical() {
    // Δt̃ = 0.4·2·R̃_min with R̃_min = 0.3 (not the 0.5 of L0 = 2 R_min)
    let d = tmp("resume-rmin");
    let scene = SMALL.replace("radius_min = 0.5\nradius_max = 0.75", "radius_min = 0.3\nradius_max = 0.45");
    assert_every_resume_is_identical(&d, &scene, 1500, |c| vec![c[0].clone(), c[c.len() - 1].clone()]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("full/summary.json")).unwrap()).unwrap();
    let dt = s["dt"].as_f64().unwrap();
    assert!((dt - 0.4 * 2.0 * 0.3).abs() < 0.4 * 2.0 * 0.3 * 0.2, "dt {dt} follows the radii drawn");
}

#[test]
fn a_reused_output_directory_holds_only_the_new_runs_outputs() {
    // an earlier run wrote VTK, stage packings and checkpoints into `o`; a run without them
    // into `o` removes them (and says which), and leaves what dimdem did not write
    let d = tmp("reuse-out");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let args =
        ["run", "s.toml", "--out", "o", "--quiet", "--vtk-every", "200", "--save-packing", "--checkpoint-every", "300"];
    let o = dimdem(&args, &d);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(d.join("o/notes.txt"), "mine").unwrap();
    for stale in ["vtk", "particles.pvd", "packing-stage1.csv"] {
        assert!(d.join("o").join(stale).exists(), "{stale} written by the first run");
    }
    assert!(!checkpoints(&d.join("o")).is_empty());
    let o = dimdem(&["run", "s.toml", "--out", "o"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("removed what an earlier run had written there: "), "{e}");
    assert!(e.contains("particles.pvd") && e.contains("vtk/") && e.contains("packing-stage1.csv"), "{e}");
    for stale in ["vtk", "particles.pvd", "contacts.pvd", "cell.pvd", "packing-stage1.csv", "packing-stage1.txt"] {
        assert!(!d.join("o").join(stale).exists(), "{stale} left from the earlier run");
    }
    assert!(checkpoints(&d.join("o")).is_empty(), "checkpoints left from the earlier run");
    assert_eq!(std::fs::read_to_string(d.join("o/notes.txt")).unwrap(), "mine");
    assert!(d.join("o/summary.json").exists() && d.join("o/history.csv").exists());
}

#[test]
fn a_resume_goes_on_writing_the_outputs_of_the_run_it_continues() {
    // resumed with no output option, a run keeps checkpointing and writing VTK snapshots as it
    // did: the same collections and the same later checkpoints as the run never interrupted,
    // and the notice says which options were taken from the checkpoint
    let d = tmp("resume-outputs");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let args = ["--checkpoint-every", "300", "--keep-checkpoints", "1000", "--vtk-every", "200", "--quiet"];
    let o = dimdem(&[&["run", "s.toml", "--out", "full"][..], &args].concat(), &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let cks = checkpoints(&d.join("full"));
    assert!(cks.len() >= 3, "{cks:?}");
    let from = &cks[cks.len() / 2];
    let o = dimdem(&["run", "--resume", from.to_str().unwrap(), "--out", "res"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("resuming with the run's own output options: --checkpoint-every 300 --keep-checkpoints 1000 --vtk-every 200"),
        "{e}"
    );
    let names = |dir: &str| -> Vec<String> {
        checkpoints(&d.join(dir)).iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect()
    };
    let later: Vec<String> =
        names("full").into_iter().filter(|n| n.as_str() > from.file_name().unwrap().to_str().unwrap()).collect();
    assert!(!later.is_empty());
    assert_eq!(names("res"), later, "the checkpoints after the resume's");
    for pvd in ["particles.pvd", "contacts.pvd", "cell.pvd"] {
        let (a, b) =
            (std::fs::read_to_string(d.join("res").join(pvd)), std::fs::read_to_string(d.join("full").join(pvd)));
        assert_eq!(a.unwrap(), b.unwrap(), "{pvd}");
    }
    // an option given on the resume's command line wins
    let o = dimdem(
        &["run", "--resume", from.to_str().unwrap(), "--out", "res2", "--quiet", "--checkpoint-every", "100000"],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(names("res2").is_empty(), "{:?}", names("res2"));
}

#[test]
fn resume_in_the_second_of_three_stages_is_bit_identical() {
    let d = tmp("resume-three");
    // the second stage damps on its own: a resume in it must still report the scene's α̃
    let scene = SMALL.to_string() + "[[stage]]\nkind = \"relax\"\nmax_steps = 400\n";
    let scene = scene.replace("until_axial_strain = 0.02", "until_axial_strain = 0.01\ndamping_ratio = 0.05");
    std::fs::write(d.join("probe.toml"), &scene).unwrap();
    let o = dimdem(&["run", "probe.toml", "--out", "probe", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let hist = std::fs::read_to_string(d.join("probe/history.csv")).unwrap();
    assert_every_resume_is_identical(&d, &scene, 250, |cks| {
        let in_second: Vec<PathBuf> = cks
            .iter()
            .filter(|c| {
                let step: u64 = c.file_stem().unwrap().to_string_lossy()[11..].parse().unwrap();
                stage_at(&hist, step) == 1
            })
            .cloned()
            .collect();
        assert!(!in_second.is_empty(), "no checkpoint fell in the second stage");
        vec![in_second[0].clone(), in_second[in_second.len() - 1].clone()]
    });
}

#[test]
fn a_dense_stressed_packing_is_accepted_as_the_starting_state() {
    let d = tmp("dense");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = dimdem(&["run", "s.toml", "--out", "a", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let relax = SMALL
        .replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"a/final_packing.csv\"\n");
    let relax =
        relax[..relax.find("[[stage]]").unwrap()].to_string() + "[[stage]]\nkind = \"relax\"\nmax_steps = 500\n";
    std::fs::write(d.join("r.toml"), relax).unwrap();
    let o = dimdem(&["run", "r.toml", "--out", "b", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("b/summary.json")).unwrap()).unwrap();
    let a: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("a/summary.json")).unwrap()).unwrap();
    // the packing starts stressed: held in a fixed cell, it keeps its mean stress (the
    // history of tangential forces is not in the file, so the stress relaxes somewhat)
    let (p0, p1) = (a["final"]["p"].as_f64().unwrap(), s["final"]["p"].as_f64().unwrap());
    assert!(p1 > 0.5 * p0 && p1 < 1.5 * p0, "p before {p0}, after relaxing {p1}");
    assert!(s["final"]["z"].as_f64().unwrap() > 3.0);
}

/// The columns of `sweep.csv` by name, and its rows split.
fn sweep_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let csv = std::fs::read_to_string(path).unwrap();
    let cols: Vec<String> = csv.lines().next().unwrap().split(',').map(String::from).collect();
    let rows = csv
        .lines()
        .skip(1)
        .map(|l| {
            // the last column, the message, is quoted and may hold commas
            let (head, msg) = l.split_once(",\"").unwrap_or((l, ""));
            let mut v: Vec<String> = head.split(',').map(String::from).collect();
            v.push(msg.trim_end_matches('"').to_string());
            v
        })
        .collect();
    (cols, rows)
}

#[test]
fn sweep_writes_its_csv_and_two_charts_and_keeps_failures() {
    let d = tmp("sweep");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = dimdem(&["sweep", "s.toml", "--out", "sw", "--jobs", "2", "--replicas", "3"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let (cols, rows) = sweep_csv(&d.join("sw/sweep.csv"));
    let want = "knob,value,replicas,failed,wall_s,steps,err_qp_small,se_qp_small,err_qp_window,se_qp_window,err_ev_end,se_ev_end,significant,status";
    assert!(cols.join(",").starts_with(want), "{cols:?}");
    let col = |name: &str| cols.iter().position(|c| c == name).unwrap();
    for knob in [
        "reference",
        "reference_check",
        "scene",
        "strain_rate",
        "damping_ratio",
        "damp_rotations",
        "dt_over_dt_c",
        "rigorous_policy",
        "precision_f32",
        "math_micromath",
        "adaptive",
        "sample_size",
        "stability_map",
        "stability_map_adaptive",
    ] {
        assert!(rows.iter().any(|r| r[0] == knob), "knob {knob} missing");
    }
    let find = |knob: &str, value: &str| rows.iter().find(|r| r[0] == knob && r[1] == value).unwrap();
    let num = |r: &Vec<String>, c: &str| r[col(c)].parse::<f64>().unwrap();
    // every configuration ran on the three replicas; the reference is exact against itself
    let reference = find("reference", "0.125");
    assert_eq!((num(reference, "replicas"), num(reference, "failed")), (3.0, 0.0));
    assert_eq!((num(reference, "err_qp_small"), num(reference, "se_qp_small")), (0.0, 0.0));
    assert_eq!(reference[col("status")], "ok");
    // the scene's own settings, and the knob that gives them again (its ξ = 0.2), are the
    // same runs, bit for bit: the same errors
    let (a, b) = (find("scene", "1"), find("damping_ratio", "0.2"));
    for c in ["err_qp_small", "se_qp_small", "err_qp_window", "err_ev_end", "steps"] {
        assert_eq!(num(a, c), num(b, c), "{c}");
    }
    // errors carry standard errors; a significant one is beyond 2 SE
    for r in
        rows.iter().filter(|r| r[col("status")] == "ok" && !r[0].starts_with("stability_map") && r[0] != "reference")
    {
        let (e, se) = (num(r, "err_qp_small"), num(r, "se_qp_small"));
        assert!(e.is_finite() && se.is_finite() && se > 0.0, "{r:?}");
        assert_eq!(
            r[col("significant")] == "true",
            e.abs() > 2.0 * se
                || num(r, "err_qp_window").abs() > 2.0 * num(r, "se_qp_window")
                || num(r, "err_ev_end").abs() > 2.0 * num(r, "se_ev_end"),
            "{r:?}"
        );
    }
    // the adaptive step is never refused for stability; a refused run is kept with its
    // replicas counted as failed and its message
    assert!(rows.iter().filter(|r| r[0] == "adaptive").all(|r| r[col("status")] == "ok"));
    let refused = rows.iter().find(|r| r[col("status")] == "unstable").expect("a failed run is kept as a failure");
    assert!(num(refused, "failed") >= 1.0 && refused.last().unwrap().contains("stability bound"), "{refused:?}");
    for chart in ["speed_accuracy.svg", "stability_map.svg"] {
        assert!(std::fs::read_to_string(d.join("sw").join(chart)).unwrap().starts_with("<svg"));
    }
}

/// `advise` on a small scene writes an `advice.toml` that runs, and whose errors, measured again
/// on the same prepared packings against the same reference (`advise advice.toml --from`), are
/// what `advice.json` reports, bit for bit.
#[test]
fn advise_writes_a_scene_that_runs_and_whose_errors_it_reports() {
    let d = tmp("advise");
    let scene = SMALL
        .replace("count = 64", "count = 125")
        .replace("until_axial_strain = 0.02", "until_axial_strain = 0.03")
        .replace("damping_ratio = 0.2", "damping_ratio = 0.1");
    std::fs::write(d.join("s.toml"), scene).unwrap();
    let o = dimdem(&["advise", "s.toml", "--tolerance", "0.05", "--replicas", "3", "--out", "a"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("your settings") && table.contains("advice: "), "{table}");
    let json =
        |p: &str| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(d.join(p)).unwrap()).unwrap() };
    let a = json("a/advice.json");
    for key in [
        "tolerance",
        "chosen",
        "errors",
        "standard_errors",
        "wall_s",
        "scene_wall_s",
        "speedup_vs_scene",
        "scene_errors",
    ] {
        assert!(!a[key].is_null(), "advice.json has no {key}: {a}");
    }
    assert_eq!(a["tolerance"].as_f64(), Some(0.05));
    // when the advice meets the tolerance, every error is within it at 2 SE
    if a["met"].as_bool() == Some(true) {
        for m in ["qp_small", "qp_window", "ev_end"] {
            let (e, se) = (a["errors"][m].as_f64().unwrap(), a["standard_errors"][m].as_f64().unwrap());
            assert!(e.abs() + 2.0 * se <= 0.05, "{m}: {e} ± {se}");
        }
    }
    // it runs as it is
    let o = dimdem(&["run", "a/advice.toml", "--out", "run", "--quiet"], &d);
    assert!(o.status.success(), "advice.toml runs: {}", stderr(&o));
    let text = std::fs::read_to_string(d.join("a/advice.toml")).unwrap();
    assert!(text.contains("# advised") || a["measured_by"] == "scene = 1", "a changed line says why: {text}");
    // measured again: the same runs, the same errors
    let o = dimdem(&["advise", "a/advice.toml", "--from", "a", "--tolerance", "0.05", "--out", "b"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let b = json("b/advice.json");
    assert_eq!(b["scene_errors"], a["errors"], "advice.toml measured again");
    // a scene with another sample is refused for that sweep
    let other = std::fs::read_to_string(d.join("s.toml")).unwrap().replace("seed = 5", "seed = 6");
    std::fs::write(d.join("other.toml"), other).unwrap();
    let o = dimdem(&["advise", "other.toml", "--from", "a", "--out", "c"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--from a: was swept from a scene with other particles"), "{}", stderr(&o));
}

#[test]
fn compare_charts_several_scenes_and_reports_their_differences() {
    let d = tmp("compare");
    std::fs::write(d.join("a.toml"), SMALL).unwrap();
    // the same scene in SI units for glass beads: ρ = 2500, E = 70 GPa, L0 = 1 mm
    let t0 = 1e-3 * (2500.0f64 / 70e9).sqrt();
    let si = SMALL
        .replace("units = \"dimensionless\"", "units = \"si\"")
        .replace("[material]", "[material]\ndensity = 2500.0\nyoungs_modulus = 70e9")
        .replace("radius_min = 0.5", "radius_min = 0.5e-3")
        .replace("radius_max = 0.75", "radius_max = 0.75e-3")
        .replace("stress = 1e-4", "stress = 7e6")
        .replace("strain_rate = 2e-3", &format!("strain_rate = {:e}", 2e-3 / t0))
        .replace("strain_rate = 1e-4", &format!("strain_rate = {:e}", 1e-4 / t0));
    std::fs::write(d.join("b.toml"), si).unwrap();
    let o = dimdem(&["compare", "a.toml", "b.toml", "--out", "c"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let row = out.lines().find(|l| l.starts_with("b.toml,")).unwrap();
    let col = |name: &str| out.lines().next().unwrap().split(',').position(|c| c == name).unwrap();
    let dq: f64 = row.split(',').nth(col("max_dq_over_p_vs_first")).unwrap().parse().unwrap();
    assert_eq!(row.split(',').nth(col("overlap")), Some("full"), "{row}");
    // the same dimensionless inputs up to the rounding of the unit conversions
    assert!(dq < 1e-6, "invariance: max |d(q/p)| = {dq}");
    assert!(std::fs::read_to_string(d.join("c/compare.svg")).unwrap().starts_with("<svg"));
}

#[test]
fn a_closed_stdout_is_not_a_panic() {
    // `dimdem bench | head -1` once head has gone: stdout is a pipe whose reader is already
    // closed, so every write fails (EPIPE; Rust ignores SIGPIPE). The lines are dropped and
    // the command ends normally, instead of panicking in `println!`.
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_dimdem"))
        .args(["bench", "--n", "64", "--shorten", "100"])
        .stdout(writer)
        .output()
        .expect("dimdem runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{:?}: {err}", out.status);
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_after_a_step_keeps_everything_and_the_run_resumes_bit_identically() {
    let d = tmp("interrupt");
    // long enough to be interrupted mid-way (several seconds: the interrupt comes in the
    // isotropic stage, at its fourth history row)
    let scene = SMALL.replace("count = 64", "count = 1000");
    let scene = scene.replace("strain_rate = 1e-4", "strain_rate = 1e-5");
    std::fs::write(d.join("s.toml"), &scene).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_dimdem"))
        .args(["run", "s.toml", "--out", "cut", "--quiet"])
        .current_dir(&d)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("dimdem starts");
    // wait until it is stepping (a few history rows), then Ctrl-C
    let hist = d.join("cut/history.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&hist).map_or(0, |h| h.lines().count()) < 4 {
        assert!(t0.elapsed().as_secs() < 60, "no history after 60 s");
        std::thread::sleep(core::time::Duration::from_millis(20));
    }
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill runs");
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(e.contains("interrupted (Ctrl-C); resume with `dimdem run --resume"), "{e}");
    assert!(e.contains("--out cut`"), "the resume command keeps the output directory: {e}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("cut/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted", "{summary}");
    let ck = checkpoints(&d.join("cut"));
    assert_eq!(ck.len(), 1, "one checkpoint, at the step of the interrupt: {ck:?}");
    // resumed, the run ends exactly as one never interrupted
    let o = dimdem(&["run", "--resume", ck[0].to_str().unwrap(), "--out", "rest", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = dimdem(&["run", "s.toml", "--out", "whole", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = std::fs::read_to_string(d.join("whole/history.csv")).unwrap();
    assert_eq!(std::fs::read_to_string(d.join("rest/history.csv")).unwrap(), whole);
}

#[test]
fn compare_does_not_call_curves_that_do_not_overlap_equal_and_keeps_the_others_when_one_fails() {
    let d = tmp("compare-overlap");
    let short = SMALL.replace("until_axial_strain = 0.02", "until_axial_strain = 0.01");
    let extension = short.replace("strain_rate = 1e-4", "strain_rate = -1e-4").replace("= 0.01", "= -0.01");
    std::fs::write(d.join("up.toml"), &short).unwrap();
    std::fs::write(d.join("down.toml"), &extension).unwrap();
    // a scene whose shear cannot reach its strain within its budget: it fails mid-way
    let failing = short.replace("until_axial_strain = 0.01", "until_axial_strain = 0.01\nmax_steps = 20");
    std::fs::write(d.join("fail.toml"), failing).unwrap();
    let o = dimdem(&["compare", "up.toml", "down.toml", "fail.toml", "--out", "c"], &d);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{out}{e}");
    assert!(e.contains("1 of 3 runs failed: fail.toml: stage 2 (triaxial)"), "{e}");
    let header: Vec<&str> = out.lines().next().unwrap().split(',').collect();
    let field = |scene: &str, name: &str| -> String {
        let row = out.lines().find(|l| l.starts_with(&format!("{scene},"))).unwrap();
        row.split(',').nth(header.iter().position(|c| *c == name).unwrap()).unwrap().to_string()
    };
    // compression and extension share only eps_a = 0: no difference is reported
    assert_eq!(field("down.toml", "overlap"), "none", "{out}");
    assert_eq!(field("down.toml", "max_dq_over_p_vs_first"), "n/a", "{out}");
    // (nor a difference of their peaks or ends: they are of other loadings)
    assert_eq!(
        (field("down.toml", "d_peak_q_over_p"), field("down.toml", "d_eps_v_end")),
        ("n/a".into(), "n/a".into())
    );
    assert_eq!(field("down.toml", "curve"), "q/p-eps_a");
    assert_eq!(field("down.toml", "status"), "ok");
    // the failed run is tabulated with its status and what it computed
    assert_eq!(field("fail.toml", "status"), "budget", "{out}");
    assert_eq!(field("fail.toml", "overlap"), "partial", "{out}");
    // the others are charted
    let svg = std::fs::read_to_string(d.join("c/compare.svg")).unwrap();
    assert!(svg.contains("up.toml") && svg.contains("down.toml") && !svg.contains("fail.toml"));
    // an extension stage peaks at a negative q/p; a scene without shear has no peak
    let o = dimdem(&["run", "down.toml", "--out", "r", "--quiet"], &d);
    let msg = String::from_utf8_lossy(&o.stdout);
    let peak: f64 = msg.split("peak q/p = ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
    assert!(peak < -0.1, "{msg}");
    let iso = short[..short.find("[[stage]]\nkind = \"triaxial\"").unwrap()].to_string();
    std::fs::write(d.join("iso.toml"), &iso).unwrap();
    let o = dimdem(&["run", "iso.toml", "--out", "i", "--quiet"], &d);
    assert!(String::from_utf8_lossy(&o.stdout).contains("peak q/p = n/a (no shear stage)"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("i/summary.json")).unwrap()).unwrap();
    assert!(s["peak_q_over_p"].is_null(), "{}", s["peak_q_over_p"]);
    // and a sweep of it is refused: it has no curve to measure
    let o = dimdem(&["sweep", "iso.toml", "--out", "sw"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("this scene has none (its stages: isotropic)"), "{}", stderr(&o));
}

#[test]
fn scale_of_an_si_scene_with_a_packing_file_is_that_of_its_dimensionless_twin() {
    // the same spheres in L0 units (dimensionless scene) and in metres with L0 = 1 mm (SI)
    let d = tmp("scale-si-packing");
    let o = dimdem(&["pack", "--count", "64", "--seed", "3", "--radius-min", "0.5", "--out", "p.csv"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    // the smallest sphere exactly R_min = 0.5, so that the file's lengths are in L0 = 2·R_min
    let csv = std::fs::read_to_string(d.join("p.csv")).unwrap();
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let radius = |l: &str| l.split(',').nth(3).unwrap().parse::<f64>().unwrap();
    let k = (2..lines.len()).min_by(|&a, &b| radius(&lines[a]).total_cmp(&radius(&lines[b]))).unwrap();
    let mut v: Vec<String> = lines[k].split(',').map(str::to_string).collect();
    v[3] = "0.5".into();
    lines[k] = v.join(",");
    std::fs::write(d.join("p.csv"), lines.join("\n") + "\n").unwrap();
    let scene = SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"p.csv\"\n");
    std::fs::write(d.join("dimensionless.toml"), &scene).unwrap();
    // in SI: the file in millimetres, L0 = 1 mm
    let l0 = 1e-3;
    let t0 = l0 * (2500.0f64 / 70e9).sqrt();
    let si = scene
        .replace("units = \"dimensionless\"", "units = \"si\"")
        .replace("[material]", "[material]\ndensity = 2500.0\nyoungs_modulus = 70e9")
        .replace("packing = \"p.csv\"", "packing = \"p.csv\"\npacking_scale = 1e-3")
        .replace("stress = 1e-4", "stress = 7e6")
        .replace("strain_rate = 2e-3", &format!("strain_rate = {:e}", 2e-3 / t0))
        .replace("strain_rate = 1e-4", &format!("strain_rate = {:e}", 1e-4 / t0));
    std::fs::write(d.join("si.toml"), si).unwrap();
    for flag in ["--density", "--stiffness", "--size"] {
        let a = dimdem(&["scale", flag, "4", "dimensionless.toml"], &d);
        let b = dimdem(&["scale", flag, "4", "si.toml"], &d);
        assert!(a.status.success() && b.status.success(), "{}{}", stderr(&a), stderr(&b));
        let (a, b) = (String::from_utf8_lossy(&a.stdout), String::from_utf8_lossy(&b.stdout));
        assert_eq!(a, b, "{flag}: the SI scene's dimensionless figures are its twin's");
        // √4 for density and stiffness, 4 for size: the packing's L0 was used, not 1 m
        assert!(a.contains("speed-up: 2.000000") || a.contains("speed-up: 4.000000"), "{a}");
    }
}

#[test]
fn warnings_and_progress_lines_in_a_log() {
    let d = tmp("warn");
    // I = 1e-3·1/√1e-4 = 0.1: not quasi-static
    let scene = SMALL.replace("strain_rate = 1e-4", "strain_rate = 1e-3");
    std::fs::write(d.join("s.toml"), scene).unwrap();
    // stderr is a pipe here, not a terminal: progress comes as lines
    let o = dimdem(&["run", "s.toml", "--out", "o", "--progress-every", "0.05"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("warning: s.toml: stage 2 (triaxial): inertial number I = 0.1"), "{e}");
    assert!(e.lines().any(|l| l.starts_with("progress: stage 1 (isotropic) step ")), "{e}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("o/summary.json")).unwrap()).unwrap();
    assert_eq!(s["warnings"].as_array().unwrap().len(), 1, "{}", s["warnings"]);
    let o = dimdem(&["run", "s.toml", "--out", "q", "--quiet"], &d);
    assert!(!stderr(&o).contains("progress:"), "--quiet prints no progress");
}

#[test]
fn resume_in_the_middle_of_an_adaptive_run_is_bit_identical() {
    let d = tmp("resume-adaptive");
    let scene = SMALL.replace("dt_over_dt_c = 0.4", "time_step = \"adaptive\"\nsafety = 0.8");
    assert_every_resume_is_identical(&d, &scene, 500, |c| {
        vec![c[0].clone(), c[c.len() / 2].clone(), c[c.len() - 1].clone()]
    });
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("full/summary.json")).unwrap()).unwrap();
    let st = &s["step"];
    assert_eq!(st["time_step"]["kind"], "adaptive");
    let (lo, mean, hi) =
        (st["dt_min"].as_f64().unwrap(), st["dt_mean"].as_f64().unwrap(), st["dt_max"].as_f64().unwrap());
    assert!(lo <= mean && mean <= hi && lo < hi, "{st}");
    // it ran at 0.8 of the rigorous bound, never above it
    let worst = s["events"]["worst_dt_over_dt_crit"].as_f64().unwrap();
    assert!(worst <= 0.8 * (1.0 + 1e-12) && worst > 0.7, "worst dt/dt_crit {worst}");
    let hist = std::fs::read_to_string(d.join("full/history.csv")).unwrap();
    assert!(hist.lines().next().unwrap().split(',').any(|c| c == "dt"), "history.csv has a dt column");
}

#[test]
fn vtk_snapshots_and_saved_packings() {
    let d = tmp("vtk");
    // frictionless: a packing holds no tangential history, so read back it must give the
    // stress it was saved with
    let scene = SMALL.replace("friction = 0.5", "friction = 0.0");
    std::fs::write(d.join("s.toml"), &scene).unwrap();
    let args = [
        "run",
        "s.toml",
        "--out",
        "o",
        "--quiet",
        "--vtk-every",
        "400",
        "--save-packing",
        "--checkpoint-every",
        "3000",
    ];
    let o = dimdem(&args, &d);
    assert!(o.status.success(), "{}", stderr(&o));
    for what in ["particles", "contacts", "cell"] {
        let pvd = std::fs::read_to_string(d.join(format!("o/{what}.pvd"))).unwrap();
        let files: Vec<&str> = pvd.split("file=\"").skip(1).map(|s| s.split('"').next().unwrap()).collect();
        assert!(files.len() > 3, "{what}: {files:?}");
        let first: u64 = files[0].rsplit('-').next().unwrap().trim_end_matches(".vtu").parse().unwrap();
        assert_eq!(first, 0, "{what}: the first snapshot is the initial state, step 0: {}", files[0]);
        for f in &files {
            let vtu = std::fs::read_to_string(d.join("o").join(f)).unwrap();
            assert!(vtu.starts_with("<?xml") && vtu.contains("<UnstructuredGrid>"), "{f}");
        }
    }
    // the packing at the end of the isotropic stage, read back by a scene that relaxes it
    let hist = std::fs::read_to_string(d.join("o/history.csv")).unwrap();
    let rows: Vec<Vec<&str>> = hist.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let end1 = rows.iter().rev().find(|r| r[2] == "0").unwrap();
    let relax = scene
        .replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"o/packing-stage1.csv\"\n");
    let relax = relax[..relax.find("[[stage]]").unwrap()].to_string() + "[[stage]]\nkind = \"relax\"\nmax_steps = 10\n";
    std::fs::write(d.join("r.toml"), &relax).unwrap();
    let o = dimdem(&["run", "r.toml", "--out", "r", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let again = std::fs::read_to_string(d.join("r/history.csv")).unwrap();
    let start: Vec<&str> = again.lines().nth(1).unwrap().split(',').collect();
    let p: f64 = end1[9].parse().unwrap();
    for c in [6, 7, 8] {
        let (a, b): (f64, f64) = (end1[c].parse().unwrap(), start[c].parse().unwrap());
        assert!((a - b).abs() <= 1e-9 * p, "column {c}: {a} saved, {b} read back");
    }
    // the Yade text of the same packing holds the same spheres
    let yade = relax.replace("o/packing-stage1.csv", "o/packing-stage1.txt");
    std::fs::write(d.join("y.toml"), yade).unwrap();
    let o = dimdem(&["run", "y.toml", "--out", "y", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let (r1, y1) =
        (again.lines().nth(1).unwrap().to_string(), std::fs::read_to_string(d.join("y/history.csv")).unwrap());
    assert_eq!(
        r1.split(',').take(12).collect::<Vec<_>>(),
        y1.lines().nth(1).unwrap().split(',').take(12).collect::<Vec<_>>()
    );
    // resumed, the run writes the same snapshots
    let ck = checkpoints(&d.join("o"));
    let o = dimdem(&["run", "--resume", ck[0].to_str().unwrap(), "--out", "res", "--quiet", "--vtk-every", "400"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    for what in ["particles.pvd", "contacts.pvd", "cell.pvd"] {
        assert_eq!(
            std::fs::read_to_string(d.join("res").join(what)).unwrap(),
            std::fs::read_to_string(d.join("o").join(what)).unwrap(),
            "{what}"
        );
    }
    // every snapshot, those before the checkpoint (taken from its run) and those after it
    let names: Vec<_> = std::fs::read_dir(d.join("o/vtk")).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(names.len() > 9);
    for name in names {
        let (a, b) = (
            std::fs::read(d.join("res/vtk").join(&name)).unwrap(),
            std::fs::read(d.join("o/vtk").join(&name)).unwrap(),
        );
        assert!(a == b, "{name:?} differs after the resume");
    }
}

/// SMALL with its triaxial stage replaced by `stage` (a `[[stage]]` table's text).
fn small_with(stage: &str) -> String {
    let i = SMALL.find("[[stage]]\nkind = \"triaxial\"").unwrap();
    format!("{}{stage}", &SMALL[..i])
}

#[test]
fn the_general_cell_stages_run_and_write_their_columns() {
    // each stage kind of the general cell on the small scene: it runs, ends as its keys say,
    // and its columns carry the shear plane's measures
    let d = tmp("stages");
    let cases: [(&str, &str); 5] = [
        (
            "[[stage]]\nkind = \"simple_shear\"\nshear_rate = 1e-3\nnormal_stress = 1e-4\nuntil_shear_strain = 0.05\n",
            "simple_shear",
        ),
        (
            "[[stage]]\nkind = \"simple_shear\"\nplane = \"zx\"\nconstant_volume = true\nshear_rate = -1e-4\ncycles = 2\namplitude = 0.005\n",
            "cyclic",
        ),
        ("[[stage]]\nkind = \"constant_p\"\nstrain_rate = 1e-4\nuntil_axial_strain = 0.01\n", "constant_p"),
        ("[[stage]]\nkind = \"true_triaxial\"\nb = 0.5\nstrain_rate = 1e-4\nuntil_axial_strain = 0.01\n", "true_triaxial"),
        (
            "[[stage]]\nkind = \"deformation\"\nvelocity_gradient = [[0.0, 1e-3, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\nstress = { yy = 1e-4 }\nduration = 20.0\n",
            "deformation",
        ),
    ];
    for (stage, what) in cases {
        std::fs::write(d.join("s.toml"), small_with(stage)).unwrap();
        let out = format!("res-{what}");
        let o = dimdem(&["run", "s.toml", "--out", &out, "--quiet"], &d);
        assert!(o.status.success(), "{what}: {}", stderr(&o));
        let hist = std::fs::read_to_string(d.join(&out).join("history.csv")).unwrap();
        let mut lines = hist.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |n: &str| header.iter().position(|h| *h == n).unwrap_or_else(|| panic!("{n} missing"));
        let rows: Vec<Vec<f64>> = lines
            .filter(|l| l.split(',').nth(2) == Some("1"))
            .map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect())
            .collect();
        let last = rows.last().unwrap();
        let (gamma, tau, cycle, t) = (last[col("gamma")], last[col("tau")], last[col("cycle")], last[col("t")]);
        match what {
            "simple_shear" => assert!(gamma >= 0.05 && tau > 0.0 && last[col("tau_over_sigma_n")] > 0.0),
            "cyclic" => {
                // γ_zx went to −A first (the negative rate), the stage ended after two cycles;
                // the rows, every 50 steps of 0.4·1e-4 in γ, come within 0.002 of ±A
                let g: Vec<f64> = rows.iter().map(|r| r[col("gamma")]).collect();
                let (lo, hi) = g.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
                assert!((-0.005 - 1e-5..-0.003).contains(&lo) && (0.003..=0.005 + 1e-5).contains(&hi), "{lo} {hi}");
                let first_negative = g.iter().position(|x| *x < -0.002).unwrap();
                assert!(g[..first_negative].iter().all(|x| *x <= 1e-12), "the first half cycle goes to -A");
                assert_eq!(cycle, 2.0);
                assert!(rows.iter().any(|r| r[col("cycle")] == 1.0));
                assert!(last[col("eps_v")].abs() < 1e-12);
            }
            "constant_p" | "true_triaxial" => {
                assert!(last[col("eps_a")] >= 0.01);
                let p = last[col("p")];
                assert!((p - 1e-4).abs() < 0.05e-4, "{what}: p = {p}");
            }
            "deformation" => {
                let t0 = rows[0][col("t")];
                assert!(t - t0 >= 20.0 * (1.0 - 1e-9) && t - t0 < 21.0, "{t} {t0}");
                // the plane is the one the velocity gradient shears, xy: F_xy = L_xy·∫F_yy dt,
                // 1e-3·(t − t0) to the servo's change of F_yy (σ_yy held: under 0.1 % here)
                assert!((gamma - 1e-3 * (t - t0)).abs() < 1e-3 * gamma, "{gamma} at t − t0 = {}", t - t0);
            }
            _ => unreachable!(),
        }
        assert!(d.join(&out).join("stress_path.svg").exists());
        // the summary reports the shear of a stage driven in a plane: the stage's and the
        // final state's γ, τ, τ/σ_n, and for simple shear the peak τ/σ_n and its γ
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join(&out).join("summary.json")).unwrap()).unwrap();
        let shear = &s["stages"][1]["shear"];
        match what {
            "simple_shear" | "cyclic" | "deformation" => {
                let plane = if what == "cyclic" { "zx" } else { "xy" };
                assert_eq!(shear["plane"], plane, "{what}: {shear}");
                assert_eq!(shear["gamma"].as_f64(), Some(gamma), "{what}: {shear}");
                assert_eq!(s["final"]["shear"], *shear, "{what}: the final state is the stage's end");
            }
            _ => assert!(shear.is_null() && s["final"]["shear"].is_null(), "{what}: {shear}"),
        }
        let stdout = String::from_utf8_lossy(&o.stdout);
        if what == "simple_shear" {
            // tracked at every step, at least the largest of the rows (to the round-off of the
            // force pass's stress against the measured one)
            let peak = s["peak_tau_over_sigma_n"].as_f64().unwrap();
            let rows_max = rows.iter().map(|r| r[col("tau_over_sigma_n")]).fold(0.0f64, f64::max);
            assert!(peak >= rows_max * (1.0 - 1e-9), "peak {peak} below the rows' {rows_max}");
            assert!(s["gamma_at_peak"].as_f64().unwrap() > 0.0);
            assert!(s["peak_q_over_p"].is_null());
            assert!(stdout.contains(&format!("peak tau/sigma_n = {peak:.4} at gamma = ")), "{stdout}");
        }
    }
    // the sheared cell's final packing states its matrix and starts another run as it is
    let text = std::fs::read_to_string(d.join("res-simple_shear/final_packing.csv")).unwrap();
    let cell: Vec<f64> =
        text.lines().next().unwrap()["# cell".len()..].split_whitespace().map(|x| x.parse().unwrap()).collect();
    assert_eq!(cell.len(), 9, "{}", text.lines().next().unwrap());
    assert!(cell[1] > 0.0, "the xy tilt of a shear to gamma = 0.05 is positive");
    let again = SMALL.replace(
        "count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n",
        "packing = \"res-simple_shear/final_packing.csv\"\n",
    );
    let i = again.find("[[stage]]").unwrap();
    std::fs::write(d.join("again.toml"), format!("{}[[stage]]\nkind = \"relax\"\nmax_steps = 10\n", &again[..i]))
        .unwrap();
    let o = dimdem(&["run", "again.toml", "--out", "again", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let text2 = std::fs::read_to_string(d.join("again/final_packing.csv")).unwrap();
    assert_eq!(text2.lines().next(), text.lines().next(), "the same cell");
}

#[test]
fn bad_general_cell_stages_are_one_line_errors() {
    let d = tmp("bad-stages");
    let cases = [
        ("[[stage]]\nkind = \"simple_shear\"\nplane = \"xx\"\nshear_rate = 1e-3\nuntil_shear_strain = 0.1\n", "`plane` = \"xx\""),
        ("[[stage]]\nkind = \"simple_shear\"\nshear_rate = 1e-3\n", "`until_shear_strain` is required"),
        (
            "[[stage]]\nkind = \"simple_shear\"\nshear_rate = 1e-3\nconstant_volume = true\nnormal_stress = 1e-4\nuntil_shear_strain = 0.1\n",
            "cannot be combined with constant_volume",
        ),
        ("[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-4\ncycles = 2\n", "`amplitude` is required with `cycles`"),
        (
            "[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-4\nuntil_axial_strain = 0.1\ncycles = 2\namplitude = 0.01\n",
            "cannot be combined with `cycles`",
        ),
        ("[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-4\namplitude = 0.01\n", "needs `cycles`"),
        ("[[stage]]\nkind = \"true_triaxial\"\nb = 1.5\nstrain_rate = 1e-4\nuntil_axial_strain = 0.1\n", "`b` = 1.5"),
        (
            "[[stage]]\nkind = \"deformation\"\nvelocity_gradient = [[0.0, 1e-3, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\nstress = { qq = 1e-4 }\nduration = 20.0\n",
            "unknown field `qq`",
        ),
        (
            "[[stage]]\nkind = \"deformation\"\nvelocity_gradient = [[0.0, 1e-3, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\nstress = { xx = -1e-4, xy = -1e-5 }\nduration = 20.0\n",
            "`xx` = -0.0001: a held normal stress must be > 0",
        ),
        (
            "[[stage]]\nkind = \"deformation\"\nvelocity_gradient = [[0.0, 1e-3, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\nstress = { yy = 0.0 }\nduration = 20.0\n",
            "`yy` = 0: a held normal stress must be > 0",
        ),
        (
            "[[stage]]\nkind = \"simple_shear\"\nshear_rate = 1.0\nuntil_shear_strain = 0.1\n",
            "`shear_rate` = 1 per T0: moves the cell by",
        ),
    ];
    for (stage, expect) in cases {
        std::fs::write(d.join("s.toml"), small_with(stage)).unwrap();
        let o = dimdem(&["run", "s.toml", "--out", "res", "--quiet"], &d);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{stage}: {e}");
        assert!(e.contains(expect), "{stage}: expected {expect:?} in {e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
    }
}

#[test]
fn resume_in_a_cyclic_simple_shear_is_bit_identical() {
    let d = tmp("resume-cyclic");
    let scene = small_with(
        "[[stage]]\nkind = \"simple_shear\"\nshear_rate = 1e-3\nnormal_stress = 1e-4\ncycles = 2\namplitude = 0.01\n",
    );
    assert_every_resume_is_identical(&d, &scene, 1500, |c| c.iter().rev().take(3).cloned().collect());
}

#[test]
fn resume_with_local_damping_is_bit_identical() {
    // the local damping is part of the kernel's state: a resume in the shear stage that damps
    // locally, and one in the compression before it, continue as the run never stopped
    let d = tmp("resume-local");
    let scene = SMALL.replace("until_axial_strain = 0.02", "until_axial_strain = 0.02\nlocal_damping = 0.3");
    assert_every_resume_is_identical(&d, &scene, 1500, |c| vec![c[0].clone(), c[c.len() - 1].clone()]);
}

#[test]
fn resume_with_dashpots_is_bit_identical() {
    // the restitution is part of the kernel's state: resumes continue as the run never
    // stopped, and the summary records it
    let d = tmp("resume-dashpots");
    let scene = SMALL.replace("friction = 0.5", "friction = 0.5\nrestitution = 0.5");
    assert_every_resume_is_identical(&d, &scene, 1500, |c| vec![c[0].clone(), c[c.len() - 1].clone()]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("full/summary.json")).unwrap()).unwrap();
    assert_eq!(s["inputs"]["dimensionless"]["restitution"], 0.5);
}

#[test]
fn resume_with_rolling_resistance_is_bit_identical() {
    // the pairs' rolling torques are part of the state: a resumed run must carry them
    let d = tmp("resume-rolling");
    let scene = SMALL.replace("friction = 0.5", "friction = 0.5\nrolling_friction = 0.1");
    assert_every_resume_is_identical(&d, &scene, 1500, |c| vec![c[0].clone(), c[c.len() - 1].clone()]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("full/summary.json")).unwrap()).unwrap();
    assert_eq!(s["inputs"]["dimensionless"]["rolling_friction"], 0.1);
    // rolling at the cap happened and is booked in the last column of the history
    let hist = std::fs::read_to_string(d.join("full/history.csv")).unwrap();
    assert!(hist.lines().next().unwrap().ends_with(",rolling"));
    let last: f64 = hist.lines().last().unwrap().rsplit(',').next().unwrap().parse().unwrap();
    assert!(last > 0.0, "rolling loss {last}");
}

#[test]
fn a_variation_of_the_default_scene_is_not_refused_mid_run() {
    // 300 spheres from `dimdem pack --count 300 --seed 5` under the default scene's numerics:
    // at the former fixed Δt = Δt_c the isotropic stage was refused as unstable at step 688
    // (Δt/Δt_crit = 1.00015); the default's adaptive step is never refused
    let d = tmp("variation");
    assert!(dimdem(&["pack", "--count", "300", "--seed", "5", "--out", "p.csv"], &d).status.success());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let default = std::fs::read_to_string(root.join("scenes/default.toml")).unwrap();
    let particles = "count = 1000\nradius_min = 0.5             # L0 = 2 R_min\nradius_max = 0.75\nseed = 42\n";
    assert!(default.contains(particles), "the default scene's particles");
    std::fs::write(d.join("s.toml"), default.replace(particles, "packing = \"p.csv\"\n")).unwrap();
    let o = dimdem(&["run", "s.toml", "--out", "out", "--quiet"], &d);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap()).unwrap();
    let worst = s["events"]["worst_dt_over_dt_crit"].as_f64().unwrap();
    assert!(s["status"] == "ok" && worst < 1.0, "status {}, worst dt/dt_crit {worst}", s["status"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn compare_judges_simple_shear_by_tau_over_sigma_n_against_gamma() {
    // two simple shears differing in their damping: compared over gamma (not over eps_a, which
    // a simple shear leaves at 0), by tau/sigma_n; an axial scene beside them is refused
    let d = tmp("compare-simple-shear");
    let iso = &SMALL[..SMALL.find("[[stage]]\nkind = \"triaxial\"").unwrap()];
    let shear = |xi: f64| {
        format!("{iso}[[stage]]\nkind = \"simple_shear\"\nnormal_stress = 1e-4\nshear_rate = 1e-3\nuntil_shear_strain = 0.02\ndamping_ratio = {xi}\n")
    };
    std::fs::write(d.join("a.toml"), shear(0.02)).unwrap();
    std::fs::write(d.join("b.toml"), shear(0.2)).unwrap();
    std::fs::write(d.join("axial.toml"), SMALL).unwrap();
    let o = dimdem(&["compare", "a.toml", "b.toml", "--out", "c"], &d);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", stderr(&o));
    let header: Vec<&str> = out.lines().next().unwrap().split(',').collect();
    let field = |scene: &str, name: &str| -> String {
        let row = out.lines().find(|l| l.starts_with(&format!("{scene},"))).unwrap();
        row.split(',').nth(header.iter().position(|c| *c == name).unwrap()).unwrap().to_string()
    };
    assert_eq!((field("b.toml", "curve"), field("b.toml", "overlap")), ("tau/sigma_n-gamma".into(), "full".into()));
    let to: f64 = field("b.toml", "eps_a_to").parse().unwrap();
    assert!((to - 0.02).abs() < 1e-3, "the range compared is gamma's, to 0.02: {out}");
    // ten times the damping stiffens the response: a difference is measured
    let dq: f64 = field("b.toml", "max_dq_over_p_vs_first").parse().unwrap();
    assert!(dq > 0.0 && dq.is_finite(), "{out}");
    let svg = std::fs::read_to_string(d.join("c/compare.svg")).unwrap();
    assert!(svg.contains("tau/sigma_n"), "the chart's axes are simple shear's");
    let o = dimdem(&["compare", "a.toml", "axial.toml", "--out", "m"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("axial.toml: its curve is q/p-eps_a (its judged stage is triaxial) and the first scene's tau/sigma_n-gamma: they cannot be compared"),
        "{}",
        stderr(&o)
    );
    // scale judges the same curve
    let o = dimdem(&["scale", "--density", "4", "--run", "a.toml", "--out", "s"], &d);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", stderr(&o));
    assert!(out.contains("; over gamma 0.0000..0.02") && out.contains("max |d(tau/sigma_n)| = "), "{out}");
}

#[test]
fn advise_sizes_measures_each_size_against_the_largest_and_advises_the_cheapest_within_reach() {
    let d = tmp("sizes");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = dimdem(
        &["advise", "s.toml", "--sizes", "--replicas", "3", "--tolerance", "0.2", "--out", "a", "--jobs", "2"],
        &d,
    );
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", stderr(&o));
    let csv = std::fs::read_to_string(d.join("a/sizes.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // N/4 … 4N of the scene's 64 spheres; 16 are too few for its cell, so that size fails
    let counts: Vec<&str> = rows.iter().map(|r| r[col("count")]).collect();
    assert_eq!(counts, ["16", "32", "64", "128", "256"], "{csv}");
    assert_eq!((rows[0][col("failed")], rows[0][col("replicas_needed")]), ("3", "n/a"), "{csv}");
    // the largest is the reference: no bias by definition
    for m in ["ratio_at_0.005", "ratio_window", "ev_end"] {
        assert_eq!(rows[4][col(&format!("bias_{m}"))], "0.00000", "{csv}");
    }
    // the advice is the cheapest size within reach, as size_advice.json says
    let total = |r: &Vec<&str>| r[col("total_s")].parse::<f64>().ok();
    let best = rows.iter().filter_map(|r| Some((total(r)?, r[col("count")]))).min_by(|a, b| a.0.total_cmp(&b.0));
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("a/size_advice.json")).unwrap()).unwrap();
    match best {
        Some((_, count)) => {
            assert_eq!(js["chosen"]["count"].to_string(), count, "{js}");
            assert!(out.contains(&format!("advice: {count} spheres")), "{out}");
        }
        None => assert!(js["chosen"].is_null() && out.contains("no size is provably within 0.2"), "{out}"),
    }
    // a packing file has no size to vary
    std::fs::write(d.join("p.csv"), "# cell 10 10 10\nx,y,z,r\n1,1,1,0.5\n5,5,5,0.5\n").unwrap();
    std::fs::write(
        d.join("f.toml"),
        SMALL.replace("count = 64\nradius_min = 0.5\nradius_max = 0.75\nseed = 5\n", "packing = \"p.csv\"\n"),
    )
    .unwrap();
    let o = dimdem(&["advise", "f.toml", "--sizes", "--out", "b"], &d);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("f.toml: `advise --sizes` draws samples of N/4 to 4N spheres"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&d);
}
