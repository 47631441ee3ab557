//! `stress_strain.svg`: q/p and ε_v against ε_a, or τ/σ_n and ε_v against γ for simple
//! shear; `stress_path.svg`: q against p (plotters, SVG backend: no system fonts).

use plotters::prelude::*;

/// Why a chart was not drawn: the SVG backend's error (the file could not be written) or the
/// drawing's.
pub type ChartError = plotters::drawing::DrawingAreaErrorKind<std::io::Error>;

/// One curve set: label and (ε_a, q/p, ε_v) points.
#[derive(Debug, Clone)]
pub struct Series {
    /// legend label
    pub label: String,
    /// points (ε_a, q/p, ε_v)
    pub points: Vec<(f64, f64, f64)>,
}

/// A tick label of `v` on an axis spanning `span`: "0" at zero (never "-0.0"), otherwise in
/// scientific notation with the significant digits that tell ticks a tenth of the span apart
/// (`1.5e-5`, `-2e-5`): stresses in units of E are of order 1e-4, where fixed decimals print
/// every tick alike.
fn tick_label(v: f64, span: f64) -> String {
    if v.abs() <= span * 1e-9 {
        return "0".into();
    }
    let digits = ((10.0 * v.abs() / span).log10().ceil().max(0.0) as usize).min(15);
    let s = format!("{v:.digits$e}");
    let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let mantissa = if mantissa.contains('.') { mantissa.trim_end_matches('0').trim_end_matches('.') } else { mantissa };
    if exp == "0" {
        mantissa.to_string()
    } else {
        format!("{mantissa}e{exp}")
    }
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The axis titles of [`stress_strain_chart`]: x, the top panel's y; and the short names of
/// the strain and the stress ratio, for text.
#[derive(Debug, Clone, Copy)]
pub struct Axes {
    /// the strain
    pub x: &'static str,
    /// the stress ratio
    pub y: &'static str,
    /// the strain's short name
    pub strain: &'static str,
    /// the stress ratio's short name
    pub ratio: &'static str,
}

/// q/p against ε_a (axial stages).
pub const AXIAL: Axes = Axes { x: "axial strain eps_a (log, compression +)", y: "q/p", strain: "eps_a", ratio: "q/p" };
/// τ/σ_n against γ (simple shear).
pub const SHEAR: Axes = Axes { x: "shear strain gamma", y: "tau/sigma_n", strain: "gamma", ratio: "tau/sigma_n" };

impl Axes {
    /// The axes of a stage of `kind`'s curve ([`crate::scene::StageKind::curve_columns`]).
    pub fn of(kind: crate::scene::StageKind) -> Self {
        if kind == crate::scene::StageKind::SimpleShear {
            SHEAR
        } else {
            AXIAL
        }
    }
}

/// Writes the two-panel chart of `series` (AXIAL axes) to `path`.
pub fn stress_strain_chart(path: &std::path::Path, title: &str, series: &[Series]) -> Result<(), ChartError> {
    stress_strain_chart_with(path, title, series, AXIAL)
}

/// Writes the two-panel chart of `series` with the axis titles `axes` to `path`.
pub fn stress_strain_chart_with(
    path: &std::path::Path,
    title: &str,
    series: &[Series],
    axes: Axes,
) -> Result<(), ChartError> {
    let root = SVGBackend::new(path, (800, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(450);
    let all = || series.iter().flat_map(|s| s.points.iter());
    let xr = range(all().map(|p| p.0));
    let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (area, which, ylabel) in [(&top, 1usize, axes.y), (&bottom, 2usize, "volumetric strain eps_v (compression +)")]
    {
        let yr = range(all().map(|p| if which == 1 { p.1 } else { p.2 }));
        let mut chart = ChartBuilder::on(area)
            .caption(if which == 1 { title } else { "" }, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        chart.configure_mesh().x_desc(axes.x).y_desc(ylabel).draw()?;
        for (k, s) in series.iter().enumerate() {
            let c = colors[k % colors.len()];
            let pts = s.points.iter().map(|p| (p.0, if which == 1 { p.1 } else { p.2 }));
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))?
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()?;
    }
    root.present()
}

/// Writes the stress path, q against p (units of E), one curve per series (points (p, q)).
pub fn stress_path_chart(
    path: &std::path::Path,
    title: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), ChartError> {
    let root = SVGBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let all = || series.iter().flat_map(|s| s.1.iter());
    let xr = range(all().map(|p| p.0).chain(std::iter::once(0.0)));
    let yr = range(all().map(|p| p.1));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
    chart
        .configure_mesh()
        .x_desc("mean stress p (E, compression +)")
        .y_desc("deviator q = s33 - (s11 + s22)/2 (E)")
        .x_label_formatter(&|v| tick_label(*v, xr.1 - xr.0))
        .y_label_formatter(&|v| tick_label(*v, yr.1 - yr.0))
        .draw()?;
    let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    for (k, (label, pts)) in series.iter().enumerate() {
        let c = colors[k % colors.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    root.present()
}

#[cfg(test)]
mod tick_tests {
    use super::tick_label;

    #[test]
    fn tick_labels_of_small_stresses_differ_and_zero_has_no_sign() {
        // the ticks of a stress path with q from −1e-5 to 1e-5 (E), a tenth of the span apart
        let span = 2.2e-5;
        let labels: Vec<String> = (-5..=5).map(|k| tick_label(k as f64 * 2e-6, span)).collect();
        assert_eq!(labels[5], "0");
        assert_eq!(tick_label(-0.0, span), "0");
        assert_eq!((labels[0].as_str(), labels[10].as_str(), labels[6].as_str()), ("-1e-5", "1e-5", "2e-6"));
        let distinct: std::collections::BTreeSet<&String> = labels.iter().collect();
        assert_eq!(distinct.len(), labels.len(), "{labels:?}");
        // each label reads back as its tick to the digits the span needs
        for (k, l) in labels.iter().enumerate() {
            let v: f64 = l.parse().unwrap();
            assert!((v - (k as f64 - 5.0) * 2e-6).abs() < span * 1e-3, "{l}");
        }
        assert_eq!(tick_label(1.2e-4, 1e-5), "1.2e-4");
        assert_eq!(tick_label(1.25e-4, 1e-5), "1.25e-4");
        assert_eq!(tick_label(0.25, 1.0), "2.5e-1");
    }
}
