//! Rolling resistance on the default scene: the strength in drained triaxial compression rises
//! with the rolling friction μ_r, as published for spheres with rolling resistance (Iwashita &
//! Oda 1998; Ai et al. 2011; Estrada et al. 2011), compared on the same packings; the README's
//! table of it is what this test measures.

use std::path::{Path, PathBuf};
use std::process::Command;

use dimdem::sweep::ensemble::{paired, stat};

mod common;

use common::{agrees, table};

/// Packings per μ_r: a single 1,000-sphere peak scatters by 0.02–0.06 in q/p between packings
/// (standard deviation), and a step of 0.05 in μ_r raises the mean by ≈ 0.05, so sixteen are
/// needed for the rise to stand out at two standard errors.
const REPLICAS: u64 = 16;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dimdem-rolling-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The peak q/p of the default scene with rolling friction `mu_r` and packing seed `seed`,
/// sheared to ε_a = 0.05 instead of 0.10: half the cost, and the rise with μ_r is decided there
/// (the largest q/p to ε_a = 0.05 is still some 17–21 % below the peak at 0.10 at
/// every μ_r: 0.57, 0.63, 0.69 against 0.72, 0.76, 0.83 over packings 1–16, with the default
/// scene's adaptive step).
fn peak(dir: &Path, mu_r: f64, seed: u64) -> f64 {
    let scene = include_str!("../../scenes/default.toml")
        .replace("friction = 0.5\n", &format!("friction = 0.5\nrolling_friction = {mu_r}\n"))
        .replace("seed = 42", &format!("seed = {seed}"))
        .replace("until_axial_strain = 0.10", "until_axial_strain = 0.05");
    assert!(scene.contains("rolling_friction") && scene.contains(&format!("seed = {seed}\n")));
    assert!(scene.contains("until_axial_strain = 0.05"));
    let name = format!("s-{mu_r}-{seed}");
    std::fs::write(dir.join(format!("{name}.toml")), scene).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_dimdem"))
        .args(["run", &format!("{name}.toml"), "--out", &name, "--quiet"])
        .current_dir(dir)
        .output()
        .expect("dimdem runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(&name).join("summary.json")).unwrap()).unwrap();
    s["peak_q_over_p"].as_f64().unwrap()
}

/// Each step of μ_r over 0, 0.05 and 0.1 raises the largest q/p by more than twice the standard
/// error of the difference, measured pairwise: every μ_r runs on the packings of the same seeds
/// (each compressed with its own μ_r), so the packing-to-packing scatter, common to the levels,
/// cancels from the differences ([`paired`], as `dimdem sweep` measures its knobs).
#[test]
fn peak_strength_of_the_default_scene_rises_with_rolling_friction() {
    let d = tmp("peak");
    let levels = [0.0, 0.05, 0.1];
    let mut peaks_at = Vec::new();
    for mu_r in levels {
        // two runs at a time: the machine's two cores
        let seeds: Vec<u64> = (1..=REPLICAS).collect();
        let peaks: Vec<f64> = std::thread::scope(|s| {
            let halves: Vec<_> = seeds
                .chunks(REPLICAS.div_ceil(2) as usize)
                .map(|c| {
                    let d = &d;
                    s.spawn(move || c.iter().map(|&seed| peak(d, mu_r, seed)).collect::<Vec<f64>>())
                })
                .collect();
            halves.into_iter().flat_map(|h| h.join().unwrap()).collect()
        });
        eprintln!("mu_r = {mu_r}: peak q/p {peaks:.4?}");
        peaks_at.push(peaks);
    }
    // the README's table: the ensemble means and the paired rises, to the digits shown
    let rows = table("| μ_r | largest q/p to ε_a = 0.05");
    assert_eq!(rows.len(), levels.len(), "a row per μ_r in the README's table");
    let pm = |cell: &str| -> (String, String) {
        let (m, se) = cell.split_once(" ± ").unwrap_or_else(|| panic!("`mean ± SE` in {cell}"));
        (m.to_string(), se.to_string())
    };
    for k in 0..levels.len() {
        let mean = stat(&peaks_at[k]);
        eprintln!("mu_r = {}: largest q/p {:.5} ± {:.5} (SE of {})", levels[k], mean.mean, mean.se, mean.n);
        let (m, se) = pm(&rows[k][1]);
        assert!(
            agrees(&m, mean.mean) && agrees(&se, mean.se),
            "mu_r = {}: {mean:?}, the README says {}",
            levels[k],
            rows[k][1]
        );
        if k == 0 {
            continue;
        }
        let rise = paired(&peaks_at[k], &peaks_at[k - 1]);
        let (r, rse) = (rise.mean, rise.se);
        eprintln!("mu_r {} -> {}: rises by {r:.5} ± {rse:.5} (paired SE of {})", levels[k - 1], levels[k], rise.n);
        assert_eq!(rise.n, REPLICAS as usize);
        assert!(r > 2.0 * rse, "mu_r {} -> {}: rises by {r:.4} ± {rse:.4}", levels[k - 1], levels[k]);
        let (m, se) = pm(&rows[k][2]);
        assert!(
            agrees(&m, r) && agrees(&se, rse),
            "mu_r {} -> {}: {rise:?}, the README says {}",
            levels[k - 1],
            levels[k],
            rows[k][2]
        );
    }
}
