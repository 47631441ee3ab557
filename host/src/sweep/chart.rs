//! The sweep's charts: `speed_accuracy.svg` (wall time against error, ±2 SE, the noise floor,
//! the Pareto front) and `stability_map.svg`.

use std::path::Path;

use plotters::prelude::*;

use super::ensemble::pareto_front;
use super::{Outcome, RunResult};
use crate::output::ChartError;

/// The knobs drawn, each in its colour.
const KNOBS: [(&str, RGBColor); 15] = [
    ("scene", RGBColor(255, 0, 255)),
    ("strain_rate", BLUE),
    ("damping_ratio", RED),
    ("damp_rotations", RGBColor(255, 140, 0)),
    ("local_damping", RGBColor(220, 20, 60)),
    ("ramp_strain", RGBColor(128, 0, 128)),
    ("restitution", RGBColor(0, 128, 128)),
    ("dt_over_dt_c", GREEN),
    ("rigorous_policy", RGBColor(0, 100, 0)),
    ("adaptive", MAGENTA),
    ("precision_f32", CYAN),
    ("math_micromath", RGBColor(0, 0, 139)),
    ("sample_size", RGBColor(139, 69, 19)),
    ("reference_check", BLACK),
    ("reference", RGBColor(128, 128, 128)),
];

/// Wall time (one replica) against the error in q/p at the small strains, |mean| with ±2 SE
/// bars; failed configurations on the right edge; the band below 2× the reference's own
/// standard error (`noise`): errors inside it are within the scatter of the quasi-static
/// answer between packings; the Pareto front of the configurations that ran.
pub(super) fn speed_accuracy(path: &Path, res: &[Outcome], noise: f64) -> Result<(), ChartError> {
    let pts: Vec<&Outcome> = res.iter().filter(|o| !o.map && o.knob != "reference").collect();
    let ok: Vec<&&Outcome> = pts.iter().filter(|o| o.status() == "ok" && o.errors[0].mean.is_finite()).collect();
    let floor = 1e-5;
    let e = |o: &Outcome| o.errors[0].mean.abs().max(floor);
    let bar = |o: &Outcome| 2.0 * if o.errors[0].se.is_finite() { o.errors[0].se } else { 0.0 };
    let (mut x0, mut x1) = (f64::INFINITY, 0.0f64);
    let (mut y0, mut y1) = (f64::INFINITY, 0.0f64);
    for o in &ok {
        x0 = x0.min(e(o));
        x1 = x1.max(e(o) + bar(o));
        y0 = y0.min(o.wall_s().max(1e-3));
        y1 = y1.max(o.wall_s().max(1e-3));
    }
    if noise.is_finite() {
        x1 = x1.max(2.0 * noise);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (1e-4, 1.0, 0.1, 10.0);
    }
    let root = SVGBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut ch = ChartBuilder::on(&root)
        .caption("speed against accuracy, ensemble of replicas (failed runs on the right edge)", ("sans-serif", 18))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 / 3.0..x1 * 4.0).log_scale(), (y0 / 2.0..y1 * 2.0).log_scale())?;
    ch.configure_mesh()
        .x_desc("|error in q/p| at eps_a = 0.005-0.02 against the quasi-static reference (bars: 2 SE)")
        .y_desc("wall time of one replica (s)")
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| format!("{y:.2}"))
        .draw()?;
    if noise.is_finite() && noise > 0.0 {
        let band = [(x0 / 3.0, y0 / 2.0), ((2.0 * noise).max(x0 / 3.0), y1 * 2.0)];
        ch.draw_series(std::iter::once(Rectangle::new(band, RGBColor(200, 200, 200).mix(0.4).filled())))?
            .label("noise floor: 2 SE of the reference itself")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], RGBColor(200, 200, 200).filled()));
    }
    for (knob, c) in KNOBS {
        let mine: Vec<&&&Outcome> = ok.iter().filter(|o| o.knob == knob).collect();
        if mine.is_empty() && !pts.iter().any(|o| o.knob == knob) {
            continue;
        }
        ch.draw_series(mine.iter().map(|o| {
            let (x, y, b) = (e(o), o.wall_s().max(1e-3), bar(o));
            PathElement::new(vec![((x - b).max(x0 / 3.0), y), (x + b, y)], c.stroke_width(1))
        }))?;
        ch.draw_series(mine.iter().map(|o| Circle::new((e(o), o.wall_s().max(1e-3)), 5, c.filled())))?
            .label(knob)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        let bad: Vec<(f64, f64)> = pts
            .iter()
            .filter(|o| o.knob == knob && o.status() != "ok")
            .map(|o| (x1 * 3.0, o.wall_s().max(y0)))
            .collect();
        ch.draw_series(bad.iter().map(|&p| Cross::new(p, 6, c.stroke_width(2))))?;
    }
    let costs: Vec<(f64, f64)> = ok.iter().map(|o| (o.wall_s(), o.errors[0].mean.abs())).collect();
    let front: Vec<(f64, f64)> =
        pareto_front(&costs).into_iter().map(|i| (e(ok[i]), ok[i].wall_s().max(1e-3))).collect();
    ch.draw_series(LineSeries::new(front, BLACK.stroke_width(1)))?
        .label("Pareto front")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    ch.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()
}

pub(super) fn stability_map(path: &Path, res: &[Outcome]) -> Result<(), ChartError> {
    // (a case refused before it ran has no dimensionless σ0: it is listed in the CSV only)
    let cases: Vec<(&str, &RunResult)> = res
        .iter()
        .filter(|o| o.map)
        .filter_map(|o| Some((o.knob, o.runs.first()?)))
        .filter(|(_, r)| r.sigma > 0.0)
        .collect();
    let map: Vec<&RunResult> = cases.iter().map(|c| c.1).collect();
    let (mut s0, mut s1) = (f64::INFINITY, 0.0f64);
    for r in &map {
        s0 = s0.min(r.sigma);
        s1 = s1.max(r.sigma);
    }
    if !s0.is_finite() || s0 <= 0.0 {
        (s0, s1) = (1e-4, 1e-1);
    }
    let root = SVGBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut ch = ChartBuilder::on(&root)
        .caption("stability map: o accepted, x refused by the kernel", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((s0 / 2.0..s1 * 2.0).log_scale(), 0.0..3.0)?;
    ch.configure_mesh()
        .x_desc("sigma0/E (stiffness scaling raises it)")
        .y_desc("dt/dt_c (paper)")
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .draw()?;
    let of = |adaptive: bool| -> Vec<&RunResult> {
        cases.iter().filter(|c| (c.0 == "stability_map_adaptive") == adaptive).map(|c| c.1).collect()
    };
    let (adaptive, map) = (of(true), of(false));
    ch.draw_series(
        adaptive
            .iter()
            .filter(|r| r.status == "ok")
            .map(|r| TriangleMarker::new((r.sigma, r.dt_over_dt_c), 8, GREEN.filled())),
    )?
    .label("adaptive step, safety 0.8: its mean dt")
    .legend(|(x, y)| TriangleMarker::new((x + 10, y), 8, GREEN.filled()));
    ch.draw_series(
        map.iter().filter(|r| r.status == "ok").map(|r| Circle::new((r.sigma, r.dt_over_dt_c), 6, BLUE.filled())),
    )?
    .label("accepted")
    .legend(|(x, y)| Circle::new((x + 10, y), 6, BLUE.filled()));
    let other = |r: &&&RunResult| r.status != "ok" && r.status != "unstable";
    ch.draw_series(
        map.iter().filter(other).map(|r| TriangleMarker::new((r.sigma, r.dt_over_dt_c), 7, MAGENTA.filled())),
    )?
    .label("failed otherwise (servo, step budget)")
    .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, MAGENTA.filled()));
    ch.draw_series(
        map.iter()
            .filter(|r| r.status == "unstable")
            .map(|r| Cross::new((r.sigma, r.dt_over_dt_c), 7, RED.stroke_width(2))),
    )?
    .label("refused (instability)")
    .legend(|(x, y)| Cross::new((x + 10, y), 7, RED.stroke_width(2)));
    ch.draw_series(LineSeries::new(vec![(s0 / 2.0, 1.0), (s1 * 2.0, 1.0)], BLACK.stroke_width(2)))?
        .label("paper's bound dt = 2 R_min sqrt(rho/E)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    // the rigorous bound of the packing at each stress level: the last state of the accepted run
    // with the smallest step
    let mut levels: Vec<f64> = map.iter().map(|r| r.sigma).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let rig: Vec<(f64, f64)> = levels
        .iter()
        .filter_map(|&s| {
            map.iter()
                .filter(|r| r.sigma == s && r.status == "ok" && r.rigorous_over_paper.is_finite())
                .min_by(|a, b| a.dt_over_dt_c.total_cmp(&b.dt_over_dt_c))
                .map(|r| (s, r.rigorous_over_paper.min(3.0)))
        })
        .collect();
    ch.draw_series(LineSeries::new(rig, GREEN.stroke_width(2)))?
        .label("kernel's rigorous bound at the end of the stage")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN.stroke_width(2)));
    ch.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()
}
