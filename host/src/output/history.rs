//! `history.csv`: one row per output interval (and at the end of each stage).
//!
//! Columns: `step,t,stage,kind,eps_a,eps_v,s11,s22,s33,p,q,q_over_p,ufr,z,z_mech,ke,phi,
//! elastic,work,damping,friction,mindlin,dt_over_dt_crit`. t in T0, stresses in E
//! (compression positive), strains are log strains measured from the start of the stage
//! (compression positive, docs/PHYSICS.md §5), energies in E·L0³, `dt_over_dt_crit` against the
//! rigorous bound of the current contacts.

use std::fmt::Write as _;
use std::io::Write;

use dimdem_core::Measures;

/// The header line.
pub const HEADER: &str = "step,t,stage,kind,eps_a,eps_v,s11,s22,s33,p,q,q_over_p,ufr,z,z_mech,ke,phi,elastic,work,damping,friction,mindlin,dt_over_dt_crit";

/// One row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// stage index (0-based)
    pub stage: usize,
    /// stage kind name
    pub kind: &'static str,
    /// the measures
    pub m: Measures,
}

impl Row {
    /// The CSV line (no newline). Numbers are written with Rust's shortest round-trip format.
    pub fn line(&self) -> String {
        let m = &self.m;
        let mut s = String::with_capacity(256);
        let ratio = m.dt_over_dt_crit();
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            m.step,
            m.time,
            self.stage,
            self.kind,
            m.eps_a,
            m.eps_v,
            m.stress[0][0],
            m.stress[1][1],
            m.stress[2][2],
            m.p,
            m.q,
            m.q_over_p,
            m.ufr,
            m.z,
            m.z_mech,
            m.kinetic,
            m.solid_fraction,
            m.elastic,
            m.boundary_work,
            m.damping_loss,
            m.friction_loss,
            m.mindlin_loss,
            ratio
        );
        s
    }
}

/// The history: rows kept in memory (for charts and checkpoints) and written to disk as they
/// come, flushed row by row so that a failed run keeps every row it produced.
#[derive(Debug)]
pub struct History {
    file: std::io::BufWriter<std::fs::File>,
    /// every row so far
    pub rows: Vec<Row>,
    /// the text written so far (for checkpoints)
    pub text: String,
}

impl History {
    /// Creates `path` and writes the header, then `previous` (text of a resumed run).
    pub fn create(path: &std::path::Path, previous: Option<&str>) -> std::io::Result<Self> {
        let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
        let text = match previous {
            Some(t) => t.to_string(),
            None => format!("{HEADER}\n"),
        };
        file.write_all(text.as_bytes())?;
        file.flush()?;
        Ok(Self { file, rows: Vec::new(), text })
    }
    /// Appends a row.
    pub fn push(&mut self, row: Row) -> std::io::Result<()> {
        let mut l = row.line();
        l.push('\n');
        self.file.write_all(l.as_bytes())?;
        self.file.flush()?;
        self.text.push_str(&l);
        self.rows.push(row);
        Ok(())
    }
}

/// The curve of one run read back from its `history.csv` text.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ShearCurve {
    /// (ε_a, q/p, ε_v) of the rows of the last shear stage (the last stage when there is none)
    pub points: Vec<(f64, f64, f64)>,
    /// the largest UFR of those rows past ε_a = 0.005
    pub max_ufr: f64,
    /// `dt_over_dt_crit` of the last row
    pub last_dt_over_dt_crit: f64,
}

/// Reads the curve of stage `stage` (0-based; [`crate::scene::Scene::judged_stage`])
/// from a `history.csv` text.
pub fn shear_curve(hist: &str, stage: usize) -> ShearCurve {
    let mut lines = hist.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n);
    let (Some(cs), Some(ca), Some(cq), Some(cv), Some(cu), Some(cr)) =
        (col("stage"), col("eps_a"), col("q_over_p"), col("eps_v"), col("ufr"), col("dt_over_dt_crit"))
    else {
        return ShearCurve::default();
    };
    let last = stage;
    let mut c = ShearCurve::default();
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        let num = |k: usize| v.get(k).and_then(|x| x.parse::<f64>().ok());
        if let Some(x) = num(cr) {
            c.last_dt_over_dt_crit = x;
        }
        if v.get(cs).and_then(|x| x.parse::<usize>().ok()) == Some(last) {
            if let (Some(a), Some(q), Some(e)) = (num(ca), num(cq), num(cv)) {
                c.points.push((a, q, e));
            }
            if num(ca).unwrap_or(0.0) > 0.005 {
                c.max_ufr = c.max_ufr.max(num(cu).unwrap_or(0.0));
            }
        }
    }
    c
}
