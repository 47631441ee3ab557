//! Outputs of a run: `history.csv`, `summary.json`, `stress_strain.svg`, VTK snapshots.

mod chart;
mod history;
mod summary;
mod vtk;

pub use chart::{stress_strain_chart, Series};
pub use history::{shear_curve, History, Point, Row, ShearCurve, HEADER};
pub use summary::{Inputs, StageReport, Summary};
pub use vtk::{Vtk, VtkState};
