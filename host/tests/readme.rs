//! The README's commands, run, against the figures the README quotes: a figure in the README
//! that the program no longer gives fails here (the README had drifted from the program once).
//!
//! A quoted figure agrees when it is the program's value rounded to the digits shown ("2.2e-10"
//! covers [2.15e-10, 2.25e-10]); a quoted 0 must be exactly 0; step counts are exact.
//! Not run here, because they take minutes: the sweep table and the speed ratios against
//! LAMMPS (a benchmark, never a test).

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

use common::{agrees, row, table, README};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn dimdem(args: &[&str], dir: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_dimdem")).args(args).current_dir(dir).output().expect("dimdem runs");
    assert!(o.status.success(), "dimdem {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dimdem-readme-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn agreement_is_to_the_digits_shown() {
    for (shown, actual, want) in [
        ("2.2e-10", 2.211e-10, true),
        ("2.2e-10", 2.26e-10, false),
        ("0.49", 0.4878, true),
        ("0.49", 0.4849, false),
        ("96,861", 96861.0, true),
        ("96,861", 96862.0, false),
        ("0", 0.0, true),
        ("0", 1e-300, false),
        ("21.2", 21.181, true),
    ] {
        assert_eq!(agrees(shown, actual), want, "{shown} vs {actual}");
    }
}

#[test]
fn the_calculator_example_is_what_units_prints() {
    let block = README.split("```text\n$ dimdem units ").nth(1).expect("the README shows `dimdem units`");
    let (args, rest) = block.split_once('\n').unwrap();
    let shown = &rest[..rest.find("```").unwrap()];
    let mut argv = vec!["units"];
    argv.extend(args.split_whitespace());
    assert_eq!(dimdem(&argv, &root()), shown, "the README's `dimdem units {args}`");
}

#[test]
fn the_invariance_table_and_the_default_run_are_what_compare_prints() {
    let d = tmp("compare");
    let scenes = ["default.toml", "glass_beads_si.toml", "stiffness_scaled_soil_si.toml"];
    let command = format!("dimdem compare {}", scenes.map(|s| format!("scenes/{s}")).join(" "));
    assert!(README.contains(&format!("`{command}`")), "the README's command is `{command}`");
    let paths: Vec<String> = scenes.iter().map(|s| root().join("scenes").join(s).display().to_string()).collect();
    let mut args = vec!["compare"];
    args.extend(paths.iter().map(String::as_str));
    args.extend(["--out", "c"]);
    let out = dimdem(&args, &d);
    let header: Vec<&str> = out.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for (scene, readme_row) in
        scenes.iter().zip(["default (dimensionless)", "glass beads (SI)", "stiffness-scaled sand (SI)"])
    {
        let printed: Vec<&str> = out.lines().find(|l| l.contains(scene)).unwrap().split(',').collect();
        let shown = row(readme_row);
        let num = |name: &str| printed[col(name)].parse::<f64>().unwrap();
        assert!(agrees(&shown[1], num("steps")), "{scene}: steps {} vs {}", shown[1], num("steps"));
        for (k, name) in [(2, "max_dq_over_p_vs_first"), (3, "d_peak_q_over_p"), (4, "d_eps_v_end")] {
            let cell = shown[k].split_whitespace().next().unwrap();
            assert!(agrees(cell, num(name)), "{scene}: {name} is {} and the README says {}", num(name), shown[k]);
        }
        assert_eq!(printed[col("overlap")], "full");
    }
    // the default run's step count, quoted where the README introduces it
    let steps = out.lines().find(|l| l.contains("default.toml")).unwrap().split(',').nth(col("steps")).unwrap();
    let quoted = README.split("The default run").nth(1).unwrap();
    let quoted = quoted.split(" steps in about").next().unwrap().rsplit([' ', '\n']).next().unwrap();
    assert!(agrees(quoted, steps.parse().unwrap()), "the default run takes {steps} steps, the README says {quoted}");
}

#[test]
fn the_adaptive_step_figures_are_what_the_default_scene_takes() {
    // "On the default scene (safety 0.8, its step) it takes 17,562 steps in 2.3 s against
    // 16,929 at a fixed Δt = Δt_c (Δt̃ from 0.82 to 1.78 T0, mean 0.94; …)": the steps, the
    // range of Δt̃ and the fixed step's count
    let d = tmp("adaptive");
    let scene = std::fs::read_to_string(root().join("scenes/default.toml")).unwrap();
    let adaptive = "time_step = \"adaptive\" ";
    assert!(scene.contains(adaptive) && scene.contains("\nsafety = 0.8 "), "the default scene's step");
    let fixed = scene.replacen(adaptive, "dt_over_dt_c = 1.0\nstability = \"paper\"\n# ", 1).replacen(
        "\nsafety = 0.8 ",
        "\n# ",
        1,
    );
    std::fs::write(d.join("fixed.toml"), fixed).unwrap();
    let out = dimdem(&["run", "--out", "a", "--quiet"], &d);
    let number_after = |text: &str, key: &str| -> String {
        let rest = text.split(key).nth(1).unwrap_or_else(|| panic!("`{key}` in {text}"));
        rest.trim_start().split([' ', ';', ')', '\n']).next().unwrap().trim_end_matches(',').to_string()
    };
    let steps: f64 = number_after(&out, "ok: ").parse().unwrap();
    let fixed_steps: f64 =
        number_after(&dimdem(&["run", "fixed.toml", "--out", "f", "--quiet"], &d), "ok: ").parse().unwrap();
    let line = out.lines().find(|l| l.starts_with("adaptive step: dt = ")).unwrap_or_else(|| panic!("{out}"));
    let printed = |key: &str| -> f64 { number_after(line, key).parse().unwrap() };
    let (lo, hi, mean) = (printed("dt = "), printed(" to "), printed("(mean "));
    let quoted =
        README.split("On the default scene (safety 0.8, its\nstep) it takes").nth(1).expect("the README's figures");
    let quoted = quoted.replace('\n', " ");
    let q_steps = quoted.trim_start().split(' ').next().unwrap().to_string();
    let q_fixed = number_after(&quoted, " s against ");
    let range = quoted.split("Δt̃ from ").nth(1).expect("the README's range of Δt̃");
    let (q_lo, q_hi, q_mean) =
        (range.split(' ').next().unwrap().to_string(), number_after(range, " to "), number_after(range, "mean "));
    assert!(agrees(&q_steps, steps), "the adaptive run takes {steps} steps, the README says {q_steps}");
    assert!(agrees(&q_fixed, fixed_steps), "the fixed step takes {fixed_steps} steps, the README says {q_fixed}");
    for (q, v, what) in [(q_lo, lo, "smallest"), (q_hi, hi, "largest"), (q_mean, mean, "mean")] {
        assert!(agrees(&q, v), "the {what} Δt̃ is {v}, the README says {q}");
    }
}

#[test]
fn the_scaling_table_is_what_scale_prints() {
    let d = tmp("scale");
    // every row of the table, its flag and factor read from its first cell ("density ×100")
    let rows = table("| technique | in the dimensionless scale |");
    assert!(rows.len() >= 2, "the scaling table has rows: {rows:?}");
    for shown in &rows {
        let readme_row = shown[0].as_str();
        let (technique, factor) = readme_row.split_once(' ').unwrap();
        let factor = factor.trim_start_matches(['×', '÷']);
        let flag = format!("--{technique}");
        let paper = root().join("scenes/paper_style.toml").display().to_string();
        let out = dimdem(&["scale", &flag, factor, "--run", &paper, "--out", "s"], &d);
        let line = out.lines().find(|l| l.starts_with("measured: ")).expect("a measured line");
        // measured: steps A -> B (speed-up S), ...; max |d(q/p)| = X, |d peak q/p| = Y, |d eps_v(end)| = Z
        let after = |key: &str| -> f64 {
            let s = line.split(key).nth(1).unwrap_or_else(|| panic!("{key} in {line}"));
            s.trim_start().split([' ', ',', ';', ')']).next().unwrap().parse().unwrap()
        };
        let (a, b) = (after("steps "), after("-> "));
        // "1.61 (62,661 → 38,973 steps)"
        let (speedup, steps) = shown[3].split_once(" (").unwrap();
        let (sa, sb) = steps.trim_end_matches(" steps)").split_once(" → ").unwrap();
        assert!(agrees(sa, a) && agrees(sb, b), "{readme_row}: steps {a} -> {b}, the README says {steps}");
        assert!(
            agrees(speedup, after("speed-up ")),
            "{readme_row}: speed-up {}, the README says {speedup}",
            after("speed-up ")
        );
        for (k, key) in [(4, "max |d(q/p)| = "), (5, "|d peak q/p| = "), (6, "|d eps_v(end)| = ")] {
            assert!(agrees(&shown[k], after(key)), "{readme_row}: {key}{}, the README says {}", after(key), shown[k]);
        }
    }
}

#[test]
fn the_shortened_benchmark_ends_at_the_checksum_the_readme_quotes() {
    // the same path ten times faster (`--shorten 10`: 7,000 steps); the full benchmark's
    // checksum is checked by `bench/compare.sh`, which runs it
    let out = dimdem(&["bench", "--shorten", "10"], &root());
    let sum = out.split("checksum=").nth(1).unwrap().trim();
    let quoted = README.split("`dimdem bench --shorten 10` ends at `").nth(1).unwrap().split('`').next().unwrap();
    assert_eq!(sum, quoted, "the shortened benchmark's final state");
}
