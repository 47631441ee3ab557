//! The files of `dimdem run`, as a [`Sink`]: `history.csv` row by row (flushed, so a failed run
//! keeps every row), VTK snapshots, checkpoints (the newest `keep_checkpoints`), the packing at
//! the end of every stage, and at the end `summary.json`, `final_packing.csv` and the charts.

use std::collections::VecDeque;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::checkpoint::{self, Header};
use crate::error::{Error, InputError};
use crate::output::{stress_path_chart, stress_strain_chart_with, ChartError, Row, Series, Vtk, AXIAL, HEADER, SHEAR};
use crate::run::{Job, Outcome, Reporter, RunOptions, Sink};
use crate::scene::StageKind;
use crate::view::{packing_of, View};

/// `history.csv` as it is written: the file, and its text so far (a checkpoint records its
/// length and digest).
#[derive(Debug)]
struct HistoryCsv {
    path: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
    text: String,
}

impl HistoryCsv {
    /// Creates `path` with the header, or with `previous` (the rows a resumed run continues).
    fn create(path: PathBuf, previous: Option<&str>) -> Result<Self, Error> {
        let text = previous.map_or_else(|| format!("{HEADER}\n"), str::to_string);
        let io = |e| Error::io(&path, e);
        let mut file = std::io::BufWriter::new(std::fs::File::create(&path).map_err(io)?);
        file.write_all(text.as_bytes()).and_then(|()| file.flush()).map_err(io)?;
        Ok(Self { path, file, text })
    }

    fn push(&mut self, row: &Row) -> Result<(), Error> {
        let mut l = row.line();
        l.push('\n');
        self.file.write_all(l.as_bytes()).and_then(|()| self.file.flush()).map_err(|e| Error::io(&self.path, e))?;
        self.text.push_str(&l);
        Ok(())
    }
}

/// The files of a run in its output directory.
#[derive(Debug)]
pub struct Files {
    opts: RunOptions,
    history: Option<HistoryCsv>,
    vtk: Option<Vtk>,
    vtk_every: Option<u64>,
    /// lengths and velocities of the scene's units (1 and 1 for a dimensionless scene)
    units: (f64, f64),
    /// the checkpoints this run wrote, oldest first
    written: VecDeque<PathBuf>,
    /// what an earlier run had written into the directory, removed before this one starts
    cleared: Vec<String>,
}

impl Files {
    /// The files of `job`'s run with `opts`; its output directory is made here (one that cannot
    /// be is bad input, found before any step). What an earlier run wrote there is removed
    /// first, so that the directory holds this run's outputs only ([`Self::cleared`] names
    /// them), except when `job` resumes a run into its own directory: that run's files are this
    /// one's.
    pub fn create(opts: &RunOptions, job: &Job) -> Result<Self, InputError> {
        let out = &opts.out;
        std::fs::create_dir_all(out).map_err(|e| crate::error::cannot_write(out, e))?;
        let continues_here = job.resume.as_ref().is_some_and(|r| same_dir(&r.dir, out));
        let cleared = if continues_here { Vec::new() } else { clear_outputs(out)? };
        Ok(Self {
            opts: opts.clone(),
            history: None,
            vtk: None,
            vtk_every: None,
            units: (1.0, 1.0),
            written: VecDeque::new(),
            cleared,
        })
    }

    /// The names of what an earlier run had written into the directory and [`Self::create`]
    /// removed.
    pub fn cleared(&self) -> &[String] {
        &self.cleared
    }

    fn out(&self, name: &str) -> PathBuf {
        self.opts.out.join(name)
    }

    /// Writes the world's spheres as `packing-stageK.csv` (dimdem CSV with `# cell`,
    /// positions, radii and velocities) and `packing-stageK.txt` (Yade's text: `x y z r`, and a
    /// `# cell` comment), in the scene's units (m and m/s for an SI scene), so that a prepared
    /// sample can start another scene, here or in another code. Tangential contact histories
    /// are not part of a packing: a frictional sample read back starts with none.
    fn save_packing(&self, stage: usize, w: &dyn View) -> Result<(), Error> {
        let packing = packing_of(w, self.units.0, self.units.1);
        let csv = self.out(&format!("packing-stage{stage}.csv"));
        std::fs::write(&csv, crate::packing::write_csv(&packing)).map_err(|e| Error::io(&csv, e))?;
        // (a sheared cell's matrix goes into the text's `# cell` comment: Yade takes the spheres
        // and sets its cell itself, dimdem reads both back)
        let txt = self.out(&format!("packing-stage{stage}.txt"));
        std::fs::write(&txt, crate::packing::write_yade(&packing)).map_err(|e| Error::io(&txt, e))
    }

    fn snapshot(&mut self, w: &dyn View) -> Result<(), Error> {
        let dir = self.out("vtk");
        self.vtk.as_mut().map_or(Ok(()), |v| v.snapshot(w).map_err(|e| Error::io(dir, e)))
    }
}

/// Whether `a` and `b` name the same directory.
fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Whether `name` is a file `dimdem run` writes into its output directory.
fn is_run_output(name: &str) -> bool {
    let stem_ext = |prefix: &str, exts: &[&str]| {
        name.strip_prefix(prefix).is_some_and(|rest| exts.iter().any(|e| rest.ends_with(e)))
    };
    matches!(
        name,
        "history.csv"
            | "summary.json"
            | "final_packing.csv"
            | "stress_strain.svg"
            | "stress_path.svg"
            | "particles.pvd"
            | "contacts.pvd"
            | "cell.pvd"
    ) || stem_ext("checkpoint-", &[".bin"])
        || stem_ext("packing-stage", &[".csv", ".txt"])
}

/// Removes from `out` every file an earlier `dimdem run` writes (and its `vtk/` directory),
/// nothing else; returns their names, sorted.
fn clear_outputs(out: &Path) -> Result<Vec<String>, InputError> {
    let cannot = |e| crate::error::cannot_write(out, e);
    let mut cleared = Vec::new();
    for entry in std::fs::read_dir(out).map_err(cannot)? {
        let entry = entry.map_err(cannot)?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let path = entry.path();
        if name == "vtk" && path.is_dir() {
            std::fs::remove_dir_all(&path).map_err(|e| crate::error::cannot_write(&path, e))?;
            cleared.push("vtk/".to_string());
        } else if is_run_output(&name) && path.is_file() {
            std::fs::remove_file(&path).map_err(|e| crate::error::cannot_write(&path, e))?;
            cleared.push(name);
        }
    }
    cleared.sort();
    Ok(cleared)
}

impl Sink for Files {
    fn start(&mut self, job: &Job) -> Result<(), Error> {
        let res = &job.resolved;
        self.units = res.door.scales.map_or((1.0, 1.0), |s| (s.l0().0, s.velocity_unit().0));
        let previous = job.resume.as_ref().map(|r| r.history.as_str());
        self.history = Some(HistoryCsv::create(self.out("history.csv"), previous)?);
        self.vtk_every = self.opts.vtk_every.or(job.scene.numerics.vtk_every);
        if self.vtk_every.is_some() {
            let t0_s = res.door.scales.map(|s| s.t0().0);
            let state = job.resume.as_ref().and_then(|r| r.header.vtk.clone());
            let v = Vtk::create(&self.opts.out, self.opts.vtk_unwrapped, t0_s, state)
                .map_err(|e| Error::io(self.out("vtk"), e))?;
            // a run resumed into another directory takes the snapshots written before its checkpoint
            if let Some(r) = &job.resume {
                v.adopt(&r.dir).map_err(|e| Error::io(r.dir.join("vtk"), e))?;
            }
            self.vtk = Some(v);
        }
        Ok(())
    }

    fn row(&mut self, row: &Row) -> Result<(), Error> {
        self.history.as_mut().map_or(Ok(()), |h| h.push(row))
    }

    fn stage_started(&mut self, _stage: usize, w: &dyn View) -> Result<(), Error> {
        if let Some(v) = &mut self.vtk {
            v.stage_started(w);
        }
        // the initial state, before the first step: the snapshot at step 0
        if w.steps() == 0 && self.vtk.as_ref().is_some_and(|v| v.state.snapshots.is_empty()) {
            self.snapshot(w)?;
        }
        Ok(())
    }

    fn stepped(&mut self, w: &dyn View) -> Result<(), Error> {
        match self.vtk_every {
            Some(k) if w.steps() % k == 0 => self.snapshot(w),
            _ => Ok(()),
        }
    }

    fn stage_ended(&mut self, stage: usize, ok: bool, w: &dyn View) -> Result<(), Error> {
        // the end of every stage: a snapshot and, when asked, the packing
        if self.vtk.as_ref().is_some_and(|v| v.state.snapshots.last().is_none_or(|s| s.0 != w.steps())) {
            self.snapshot(w)?;
        }
        if self.opts.save_packing && ok {
            self.save_packing(stage + 1, w)?;
        }
        Ok(())
    }

    fn wants_checkpoint(&self, step: u64) -> bool {
        self.opts.checkpoint_every.is_some_and(|k| step % k == 0)
    }

    fn checkpoint(&mut self, step: u64, header: &Header, words: &[u64]) -> Result<Option<PathBuf>, Error> {
        let mut header = header.clone();
        if let Some(h) = &self.history {
            header.history_len = h.text.len() as u64;
            header.history_digest = checkpoint::digest(h.text.as_bytes());
        }
        header.vtk = self.vtk.as_ref().map(|v| v.state.clone());
        header.outputs = Some(self.opts.outputs());
        let path = self.out(&format!("checkpoint-{step:09}.bin"));
        checkpoint::write(&path, &header, words).map_err(|e| Error::io(&path, e))?;
        // only the newest `keep_checkpoints` of this run stay
        self.written.push_back(path.clone());
        while self.written.len() > self.opts.keep_checkpoints.max(1) {
            if let Some(old) = self.written.pop_front() {
                std::fs::remove_file(&old).map_err(|e| Error::io(&old, e))?;
            }
        }
        Ok(Some(path))
    }

    fn finish(&mut self, outcome: &Outcome, reporter: &mut dyn Reporter) -> Result<(), Error> {
        let s = &outcome.summary;
        let spath = self.out("summary.json");
        let text = serde_json::to_string_pretty(s).unwrap_or_default();
        std::fs::write(&spath, text).map_err(|e| Error::io(&spath, e))?;
        let ppath = self.out("final_packing.csv");
        std::fs::write(&ppath, crate::packing::write_csv(&outcome.final_packing)).map_err(|e| Error::io(&ppath, e))?;
        for (path, drawn) in charts(outcome, &self.opts.out) {
            if let Err(e) = drawn {
                reporter.warning(&format!("warning: {}: chart not written: {e}", path.display()));
            }
        }
        Ok(())
    }
}

/// Draws `stress_strain.svg` (every axial shear stage's q/p against ε_a or, with none, every
/// simple shear stage's τ/σ_n against γ, or the whole history) and `stress_path.svg` (q against
/// p of every stage) into `out`.
fn charts(outcome: &Outcome, out: &Path) -> [(PathBuf, Result<(), ChartError>); 2] {
    let h = &outcome.history;
    let stages = &outcome.summary.inputs.dimensionless.stages;
    let simple = !stages.iter().any(|st| st.kind.is_shear());
    let mut series = Vec::new();
    for (si, st) in stages.iter().enumerate() {
        let charted = if simple { st.kind == StageKind::SimpleShear } else { st.kind.is_shear() };
        let points = if charted { h.points(si, st.kind.curve_columns()) } else { Vec::new() };
        if !points.is_empty() {
            series.push(Series { label: format!("stage {} {}", si + 1, st.kind.name()), points });
        }
    }
    let axes = if simple && !series.is_empty() { SHEAR } else { AXIAL };
    if series.is_empty() {
        // no shear stage: chart the whole history against step-wise eps_a anyway
        series.push(Series { label: "all stages".into(), points: h.all_points() });
    }
    let paths: Vec<(String, Vec<(f64, f64)>)> = stages
        .iter()
        .enumerate()
        .map(|(si, st)| {
            let pts = h.points(si, ["p", "q", "q"]).into_iter().map(|(p, q, _)| (p, q)).collect();
            (format!("stage {} {}", si + 1, st.kind.name()), pts)
        })
        .filter(|(_, pts): &(String, Vec<(f64, f64)>)| !pts.is_empty())
        .collect();
    let src = &outcome.summary.scene;
    let (c, q) = (out.join("stress_strain.svg"), out.join("stress_path.svg"));
    let drawn_c = stress_strain_chart_with(&c, &format!("dimdem: {src}"), &series, axes);
    let drawn_q = stress_path_chart(&q, &format!("dimdem: {src}: stress path"), &paths);
    [(c, drawn_c), (q, drawn_q)]
}
