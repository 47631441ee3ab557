//! The command line's [`Reporter`]: on a terminal a progress bar per stage, in a log (stderr
//! not a terminal) a progress line every few seconds, and every warning on stderr, above the
//! bar.

use std::io::IsTerminal as _;
use std::time::{Duration, Instant};

use dimdem_core::Measures;
use indicatif::{ProgressBar, ProgressStyle};

use crate::run::{Reporter, StageInfo};
use crate::view::View;

/// How often a run whose stderr is not a terminal prints a progress line, by default.
pub const PROGRESS_EVERY: Duration = Duration::from_secs(5);

/// Progress and warnings on stderr.
#[derive(Debug)]
pub struct Console {
    /// draw progress (a bar on a terminal, else lines every `every`)
    progress: bool,
    /// print warnings
    warnings: bool,
    every: Duration,
    log: bool,
    bar: ProgressBar,
    stage: Option<StageInfo>,
    last_line: Instant,
    stage_clock: (Instant, u64),
}

impl Console {
    /// A console that shows progress when `progress` (lines `every` apart when stderr is not a
    /// terminal) and warnings when `warnings`.
    pub fn new(progress: bool, warnings: bool, every: Duration) -> Self {
        Self {
            progress,
            warnings,
            every,
            log: progress && !std::io::stderr().is_terminal(),
            bar: ProgressBar::hidden(),
            stage: None,
            last_line: Instant::now(),
            stage_clock: (Instant::now(), 0),
        }
    }
}

/// What a progress report shows of state `m`: ε_a, p, q/p and UFR, or for a stage driven in
/// `plane` γ, p, τ/σ_n and UFR.
fn measures(m: &Measures, plane: Option<(usize, usize)>) -> String {
    let strain = match plane {
        Some(pl) => {
            let [gamma, _, ratio] = crate::output::shear_of(m, pl);
            [format!("gamma = {gamma:.5}"), format!("tau/sigma_n = {ratio:.4}")]
        }
        None => [format!("eps_a = {:.5}", m.eps_a), format!("q/p = {:.4}", m.q_over_p)],
    };
    [strain[0].clone(), format!("p = {:.4e}", m.p), strain[1].clone(), format!("ufr = {:.4}", m.ufr)].join(", ")
}

impl Reporter for Console {
    fn warning(&mut self, message: &str) {
        if self.warnings {
            self.bar.suspend(|| eprintln!("{message}"));
        }
    }

    fn stage_started(&mut self, st: &StageInfo) {
        self.stage = Some(*st);
        self.stage_clock = (Instant::now(), st.step);
        self.bar = if self.progress && !self.log {
            let pb = st.expected_steps.map_or_else(ProgressBar::new_spinner, ProgressBar::new);
            pb.set_style(
                ProgressStyle::with_template("{spinner} stage {prefix} [{elapsed_precise}] {bar:30} {pos}/{len} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            pb.set_prefix(format!("{} {}", st.number, st.kind));
            pb
        } else {
            ProgressBar::hidden()
        };
    }

    fn stepped(&mut self, w: &dyn View) {
        let Some(st) = self.stage.filter(|_| self.log && self.last_line.elapsed() >= self.every) else { return };
        let (clock, from) = self.stage_clock;
        let per_s = (w.steps() - from) as f64 / clock.elapsed().as_secs_f64().max(1e-9);
        let m = w.measure();
        eprintln!(
            "progress: stage {} ({}) step {} ({} in the stage, {per_s:.0} steps/s): {}",
            st.number,
            st.kind,
            w.steps(),
            w.steps() - st.start_step,
            measures(&m, st.plane)
        );
        self.last_line = Instant::now();
    }

    fn row(&mut self, m: &Measures) {
        if let Some(st) = self.stage {
            self.bar.set_position(m.step - st.start_step);
            self.bar.set_message(measures(m, st.plane));
        }
    }

    fn stage_ended(&mut self) {
        self.bar.finish_and_clear();
        self.bar = ProgressBar::hidden();
    }
}
