//! `dimdem advise --sizes`: which sample size N and how many replicas K give an ensemble mean
//! within a tolerance T of the large-sample answer, at the least total cost.
//!
//! The scene is run whole (its preparation and its shear, at its own numerics) with N·f
//! spheres for f in [`SIZE_FACTORS`], K replicas each (seeds seed … seed + K − 1). The largest
//! sample is the reference, the large-sample answer. For each size and each measure m of the
//! judged curve (the stress ratio at the strains 0.005, 0.01 and 0.02, over the last 20 % of
//! the strain, and ε_v at the end; [`crate::sweep::CurveMeasures`]):
//!
//! - the size bias b_m = mean_N − mean_ref, with its standard error s_m (unpaired: other
//!   packings), what a larger sample would remove;
//! - the scatter σ_m, the standard deviation of one run, what more replicas average out.
//!
//! A size is within reach when |b_m| + 2·s_m < T for every m; it then needs
//! K_m = ⌈(2·σ_m / (T − |b_m| − 2·s_m))²⌉ replicas, so that two standard errors of its mean
//! fit in what the bias leaves, K = max(2, max_m K_m), at a cost of K times the mean wall time
//! of one run. The advice is the size of least cost. The reference's bias is 0 by definition:
//! sizes above it are not measured, and what the numerics themselves cost in accuracy (the
//! rate, the damping) is `dimdem advise` without `--sizes`.

use std::path::Path;

use serde_json::json;

use super::model::raw;
use crate::error::{Error, InputError};
use crate::scene::{ParticleSource, Scene};
use crate::sweep::ensemble::{stat, unpaired, Stat};
use crate::sweep::{replicas, run_replicas, Batch, RunResult};

/// The sample sizes measured, as factors of the scene's count: N/4 … 4N.
pub const SIZE_FACTORS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];

/// Replicas per size when none are asked for: enough for each size's scatter to be estimated
/// to about a quarter (the standard deviation of a sample standard deviation of 8 is ≈ 27 %).
pub const DEFAULT_REPLICAS: usize = 8;

/// The names of the five raw measures.
pub const MEASURES: [&str; 5] = ["ratio_at_0.005", "ratio_at_0.01", "ratio_at_0.02", "ratio_window", "ev_end"];

/// One sample size, measured.
#[derive(Debug, Clone)]
pub struct SizeRow {
    /// its factor on the scene's count
    pub factor: f64,
    /// spheres
    pub count: usize,
    /// its replicas' runs
    pub runs: Vec<RunResult>,
    /// the mean wall seconds of one whole run
    pub wall_s: f64,
    /// the size bias of each measure against the largest sample, with its standard error
    pub bias: [Stat; 5],
    /// the standard deviation of one run, each measure
    pub scatter: [f64; 5],
    /// the replicas its mean needs to be within the tolerance (none: out of reach)
    pub replicas_needed: Option<usize>,
}

impl SizeRow {
    /// Replicas that failed.
    pub fn failed(&self) -> usize {
        self.runs.iter().filter(|r| r.status != "ok").count()
    }
    /// The total wall seconds of the runs it needs.
    pub fn cost_s(&self) -> Option<f64> {
        self.replicas_needed.map(|k| k as f64 * self.wall_s)
    }
}

/// What `advise --sizes` found.
#[derive(Debug, Clone)]
pub struct SizeAdvice {
    /// the tolerance T
    pub tolerance: f64,
    /// replicas run per size
    pub replicas: usize,
    /// the sizes, smallest first
    pub rows: Vec<SizeRow>,
    /// the row advised (none within reach)
    pub chosen: Option<usize>,
}

/// The replicas a size needs for its mean to be within `tolerance` of the reference, given
/// its biases and scatters (see the module's formula); `None` when a bias alone is not
/// provably within it. A measure no run has (a strain the curve does not reach: `n` = 0) is
/// not one of the scene's.
pub fn replicas_needed(bias: &[Stat; 5], scatter: &[f64; 5], tolerance: f64) -> Option<usize> {
    let mut k = 2usize;
    for (b, sd) in bias.iter().zip(scatter).filter(|(b, _)| b.n > 0) {
        let left = tolerance - (b.mean.abs() + 2.0 * if b.se.is_finite() { b.se } else { 0.0 });
        if !(left > 0.0 && sd.is_finite()) {
            return None;
        }
        let need = (2.0 * sd / left).powi(2).ceil();
        if need > 1e6 {
            return None;
        }
        k = k.max(need as usize);
    }
    Some(k)
}

fn column(runs: &[RunResult], m: usize) -> Vec<f64> {
    runs.iter().filter(|r| r.status == "ok").map(|r| raw(&r.measures)[m]).collect()
}

/// Runs the sizes of `base` (its generated sample at each of [`SIZE_FACTORS`], `replicas`
/// each) on `batch` into `out/sizes/`, and measures them against the largest.
pub fn advise_sizes(
    base: &Scene,
    out: &Path,
    tolerance: f64,
    replicas: usize,
    batch: &dyn Batch,
) -> Result<SizeAdvice, Error> {
    let ParticleSource::Generate { count, .. } = base.particles else {
        let why = "`advise --sizes` draws samples of N/4 to 4N spheres, and this scene reads its packing from a file: give it `count` and a distribution";
        return Err(InputError::at(&base.source, None, None, why).into());
    };
    let largest = (count as f64 * SIZE_FACTORS[4]).round() as usize;
    if largest > crate::run::LARGEST {
        let why = format!(
            "= {count}: `advise --sizes` runs up to 4N = {largest} spheres, beyond the largest capacity {}{}",
            crate::run::LARGEST,
            crate::run::LARGEST_NOTE
        );
        return Err(base.error(crate::scene::Key::of("particles", "count"), why).into());
    }
    let mut jobs = Vec::new();
    for f in SIZE_FACTORS {
        for r in 0..replicas {
            let dir = out.join("sizes").join(format!("x{f}")).join(format!("r{r}"));
            let label = format!("size x {f} replica {r}");
            jobs.push(Ok((replicas::sampled(base, r, f), dir, false, Some(label))));
        }
    }
    let mut all = run_replicas(batch, jobs).into_iter().map(|r| r.unwrap_or_else(RunResult::interrupted));
    let runs: Vec<Vec<RunResult>> = SIZE_FACTORS.iter().map(|_| all.by_ref().take(replicas).collect()).collect();
    let reference = &runs[SIZE_FACTORS.len() - 1];
    if reference.iter().all(|r| r.status != "ok") {
        return Err(Error::NoSizeReference { count: largest });
    }
    let rows: Vec<SizeRow> = SIZE_FACTORS
        .iter()
        .zip(runs.iter())
        .map(|(&factor, runs)| {
            // (the reference's own bias is 0 by definition, not the difference of its runs with
            // themselves)
            let is_ref = factor == SIZE_FACTORS[SIZE_FACTORS.len() - 1];
            let bias = [0, 1, 2, 3, 4].map(|m| {
                let b = unpaired(&column(runs, m), &column(reference, m));
                if is_ref {
                    Stat { mean: 0.0, se: 0.0, n: b.n }
                } else {
                    b
                }
            });
            let scatter = [0, 1, 2, 3, 4].map(|m| {
                let s = stat(&column(runs, m));
                s.se * (s.n as f64).sqrt()
            });
            let failed = runs.iter().any(|r| r.status != "ok");
            let walls: Vec<f64> = runs.iter().filter(|r| r.status == "ok").map(|r| r.wall_s).collect();
            SizeRow {
                factor,
                count: (count as f64 * factor).round() as usize,
                wall_s: stat(&walls).mean,
                replicas_needed: if failed { None } else { replicas_needed(&bias, &scatter, tolerance) },
                runs: runs.clone(),
                bias,
                scatter,
            }
        })
        .collect();
    let chosen = (0..rows.len()).filter(|&k| rows[k].cost_s().is_some_and(f64::is_finite)).min_by(|&a, &b| {
        rows[a].cost_s().unwrap_or(f64::INFINITY).total_cmp(&rows[b].cost_s().unwrap_or(f64::INFINITY))
    });
    let advice = SizeAdvice { tolerance, replicas, rows, chosen };
    let csv = out.join("sizes.csv");
    std::fs::write(&csv, sizes_csv(&advice)).map_err(|e| Error::io(&csv, e))?;
    let js = out.join("size_advice.json");
    let text = serde_json::to_string_pretty(&to_json(&advice)).unwrap_or_default() + "\n";
    std::fs::write(&js, text).map_err(|e| Error::io(&js, e))?;
    Ok(advice)
}

/// `sizes.csv`: one row per size, each measure's bias, its standard error and the scatter.
pub fn sizes_csv(a: &SizeAdvice) -> String {
    let mut s = String::from("factor,count,replicas,failed,wall_s");
    for m in MEASURES {
        s.push_str(&format!(",bias_{m},se_bias_{m},sd_{m}"));
    }
    s.push_str(",replicas_needed,total_s\n");
    for r in &a.rows {
        s.push_str(&format!("{},{},{},{},{:.3}", r.factor, r.count, r.runs.len(), r.failed(), r.wall_s));
        for m in 0..5 {
            s.push_str(&format!(",{:.5},{:.5},{:.5}", r.bias[m].mean, r.bias[m].se, r.scatter[m]));
        }
        let opt = |x: Option<String>| x.unwrap_or_else(|| "n/a".into());
        s.push_str(&format!(
            ",{},{}\n",
            opt(r.replicas_needed.map(|k| k.to_string())),
            opt(r.cost_s().map(|c| format!("{c:.2}")))
        ));
    }
    s
}

/// The keys of `size_advice.json`.
pub fn to_json(a: &SizeAdvice) -> serde_json::Value {
    let row = |r: &SizeRow| {
        let per = |f: &dyn Fn(usize) -> f64| {
            MEASURES.iter().enumerate().map(|(m, k)| (k.to_string(), json!(f(m)))).collect::<serde_json::Map<_, _>>()
        };
        json!({
            "factor": r.factor,
            "count": r.count,
            "replicas": r.runs.len(),
            "failed": r.failed(),
            "wall_s": r.wall_s,
            "bias": per(&|m| r.bias[m].mean),
            "se_bias": per(&|m| r.bias[m].se),
            "scatter": per(&|m| r.scatter[m]),
            "replicas_needed": r.replicas_needed,
            "total_s": r.cost_s(),
        })
    };
    json!({
        "tolerance": a.tolerance,
        "replicas": a.replicas,
        "chosen": a.chosen.map(|k| json!({
            "factor": a.rows[k].factor,
            "count": a.rows[k].count,
            "replicas": a.rows[k].replicas_needed,
            "total_s": a.rows[k].cost_s(),
        })),
        "sizes": a.rows.iter().map(row).collect::<Vec<_>>(),
    })
}

/// The table `advise --sizes` prints: per size, the largest |bias| + 2 SE of the five measures
/// (and which), the largest scatter, the replicas needed and their cost.
pub fn table(a: &SizeAdvice) -> String {
    let largest = a.rows.last().map_or(0, |r| r.count);
    let mut s = format!(
        "{:<10} {:>7} {:>9} {:>26} {:>10} {:>9} {:>10}\n",
        "size", "spheres", "wall (s)", "largest |bias| + 2 SE", "sd of one", "replicas", "total (s)"
    );
    for r in &a.rows {
        let (m, worst) = (0..5)
            .filter(|&m| r.bias[m].n > 0)
            .map(|m| (m, r.bias[m].mean.abs() + 2.0 * r.bias[m].se))
            .fold((0, f64::NAN), |acc, x| if acc.1.is_nan() || x.1 > acc.1 || x.1.is_nan() { x } else { acc });
        let sd = r.scatter.iter().copied().filter(|x| x.is_finite()).fold(0.0, f64::max);
        let k = r.replicas_needed.map_or("out".into(), |k| k.to_string());
        let cost = r.cost_s().map_or("-".into(), |c| format!("{c:.1}"));
        let worst =
            if r.count == largest { "(the reference)".to_string() } else { format!("{worst:.4} ({})", MEASURES[m]) };
        s.push_str(&format!(
            "N x {:<6} {:>7} {:>9.2} {:>26} {:>10.4} {:>9} {:>10}\n",
            r.factor, r.count, r.wall_s, worst, sd, k, cost
        ));
    }
    match a.chosen {
        Some(k) => {
            let r = &a.rows[k];
            s.push_str(&format!(
                "advice: {} spheres (N x {}), {} replicas: {:.1} s of runs; every measure's mean within {} at 2 SE of the {largest}-sphere answer\n",
                r.count,
                r.factor,
                r.replicas_needed.unwrap_or(0),
                r.cost_s().unwrap_or(f64::NAN),
                a.tolerance
            ));
        }
        None => s.push_str(&format!(
            "no size is provably within {} of the {largest}-sphere answer with {} replicas (the bias is not resolved): run more replicas\n",
            a.tolerance, a.replicas
        )),
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(mean: f64, se: f64) -> Stat {
        Stat { mean, se, n: 8 }
    }

    #[test]
    fn the_replicas_a_size_needs_follow_its_scatter_in_what_its_bias_leaves() {
        // T = 0.02: a bias of 0.005 ± 0.0025 leaves 0.01 for two SE of the mean: σ = 0.02
        // needs (2·0.02/0.01)² = 16 replicas; σ = 0.002, 2 (the floor)
        let b = [s(0.005, 0.0025), s(0.0, 0.0), s(0.0, 0.0), s(0.0, 0.0), s(0.0, 0.0)];
        assert_eq!(replicas_needed(&b, &[0.02, 0.0, 0.0, 0.0, 0.0], 0.02), Some(16));
        assert_eq!(replicas_needed(&b, &[0.002; 5], 0.02), Some(2));
        // the largest need of the five decides
        assert_eq!(replicas_needed(&b, &[0.002, 0.002, 0.002, 0.002, 0.03], 0.02), Some(9));
        // a bias not provably within T is out of reach, however many replicas
        let far = [s(0.015, 0.003), s(0.0, 0.0), s(0.0, 0.0), s(0.0, 0.0), s(0.0, 0.0)];
        assert_eq!(replicas_needed(&far, &[0.001; 5], 0.02), None);
        assert_eq!(replicas_needed(&b, &[f64::NAN; 5], 0.02), None);
        // a measure no run has (the curve stops short of its strain) does not count
        let short =
            [s(0.005, 0.0025), s(0.0, 0.0), Stat { mean: f64::NAN, se: f64::NAN, n: 0 }, s(0.0, 0.0), s(0.0, 0.0)];
        assert_eq!(replicas_needed(&short, &[0.02, 0.0, f64::NAN, 0.0, 0.0], 0.02), Some(16));
    }
}
