//! Rolling resistance on the default scene: the peak q/p of drained triaxial compression rises
//! with the rolling friction μ_r, as published for spheres with rolling resistance (Iwashita &
//! Oda 1998; Ai et al. 2011; Estrada et al. 2011), compared on ensemble means.

use std::path::{Path, PathBuf};
use std::process::Command;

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

/// The peak q/p of the default scene with rolling friction `mu_r` and packing seed `seed`.
fn peak(dir: &Path, mu_r: f64, seed: u64) -> f64 {
    let scene = include_str!("../../scenes/default.toml")
        .replace("friction = 0.5\n", &format!("friction = 0.5\nrolling_friction = {mu_r}\n"))
        .replace("seed = 42", &format!("seed = {seed}"));
    assert!(scene.contains("rolling_friction") && scene.contains(&format!("seed = {seed}\n")));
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

/// Mean and standard error of the mean.
fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Each step of μ_r over 0, 0.05 and 0.1 raises the ensemble mean of the peak q/p by more than
/// twice the standard error of the difference (the packings are prepared with the rolling
/// resistance on, so the ensembles are independent).
#[test]
fn peak_strength_of_the_default_scene_rises_with_rolling_friction() {
    let d = tmp("peak");
    let levels = [0.0, 0.05, 0.1];
    let mut stats = Vec::new();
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
        let (m, se) = mean_se(&peaks);
        eprintln!("mu_r = {mu_r}: peak q/p {m:.4} +- {se:.4} (SE), {peaks:.3?}");
        stats.push((m, se));
    }
    for k in 1..levels.len() {
        let ((a, sa), (b, sb)) = (stats[k - 1], stats[k]);
        let se = (sa * sa + sb * sb).sqrt();
        assert!(b - a > 2.0 * se, "mu_r {} -> {}: peak q/p {a:.4} -> {b:.4}, SE {se:.4}", levels[k - 1], levels[k]);
    }
}
