//! Outputs of a run: the history and the summary in memory, and the files of `dimdem run`
//! (`history.csv`, `summary.json`, `stress_strain.svg`, `stress_path.svg`, VTK snapshots,
//! checkpoints, saved packings) as a sink ([`Files`]).

mod chart;
mod end_state;
mod files;
mod history;
mod summary;
mod vtk;

pub use end_state::EndState;
pub use files::Files;

pub use chart::{
    stress_path_chart, stress_strain_chart, stress_strain_chart_with, Axes, ChartError, Series, AXIAL, SHEAR,
};
pub use history::{ratio_to_normal, shear_of, value_at, History, Row, ShearCurve, COLUMNS, HEADER, NUMERIC};
pub use summary::{
    Dimensionless, FinalState, Inputs, Physical, PhysicalStage, ShearReport, StageReport, StepStats, Summary,
    TimeStepRecord,
};
pub use vtk::{Vtk, VtkState};
