//! Outputs of a run: `history.csv`, `summary.json`, `stress_strain.svg`, `stress_path.svg`,
//! VTK snapshots.

mod chart;
mod history;
mod summary;
mod vtk;

pub use chart::{stress_path_chart, stress_strain_chart, stress_strain_chart_with, Axes, Series, AXIAL, SHEAR};
pub use history::{shear_curve, value_at, History, Point, Row, ShearCurve, HEADER};
pub use summary::{Inputs, StageReport, Summary};
pub use vtk::{Vtk, VtkState};
