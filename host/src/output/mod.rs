//! Outputs of a run: `history.csv`, `summary.json`, `stress_strain.svg`.

mod chart;
mod history;
mod summary;

pub use chart::{stress_strain_chart, Series};
pub use history::{shear_curve, History, Point, Row, ShearCurve, HEADER};
pub use summary::{Inputs, StageReport, Summary};
