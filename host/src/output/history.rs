//! `history.csv`: one row per output interval (and at the end of each stage).
//!
//! Columns: `step,t,stage,kind,eps_a,eps_v,s11,s22,s33,p,q,q_over_p,ufr,z,z_mech,ke,phi,
//! elastic,work,damping,friction,mindlin,dt_over_dt_crit,dt,s12,s23,s13,sigma1,sigma2,sigma3,
//! major_angle,gamma,tau,tau_over_sigma_n,phi_mob,cycle,rolling`. t in T0, stresses in E (compression
//! positive, the shear components symmetrised), strains are log strains measured from the
//! start of the stage (compression positive, docs/PHYSICS.md §5), energies in E·L0³,
//! `dt_over_dt_crit` against the rigorous bound of the current contacts, `dt` the Δt̃ of the
//! next step (T0).
//!
//! The stage's shear plane (i, j) is a simple shear's (v_i = γ̇·x_j), xz for any other stage:
//! `gamma` = F_ij since the stage's start, `tau` = −σ_ij (positive when it resists the
//! shearing), `tau_over_sigma_n` = τ/σ_jj; `sigma1..3` are the principal stresses, largest
//! first, `major_angle` the angle (degrees, in (−90, 90]) of σ1's direction in the plane, from
//! axis i towards axis j; `phi_mob` = asin((σ1 − σ3)/(σ1 + σ3)) the mobilised friction angle
//! (degrees); `cycle` the current cycle of a cyclic stage (1-based, 0 for others); `rolling`
//! the work dissipated by rolling resistance at its cap (0 without it; `mindlin` includes the
//! rolling spring's U·Δk_r/k_r).

use std::fmt::Write as _;
use std::io::Write;

use dimdem_core::Measures;

/// The header line.
pub const HEADER: &str = "step,t,stage,kind,eps_a,eps_v,s11,s22,s33,p,q,q_over_p,ufr,z,z_mech,ke,phi,elastic,work,damping,friction,mindlin,dt_over_dt_crit,dt,s12,s23,s13,sigma1,sigma2,sigma3,major_angle,gamma,tau,tau_over_sigma_n,phi_mob,cycle,rolling";

/// One row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// stage index (0-based)
    pub stage: usize,
    /// stage kind name
    pub kind: &'static str,
    /// the measures
    pub m: Measures,
    /// the stage's shear plane (i, j)
    pub plane: (usize, usize),
    /// the current cycle (0: not cyclic)
    pub cycle: u32,
}

/// The shear-plane columns of a row: γ, τ, τ/σ_n, the angle of σ1 in the plane (degrees) and
/// the mobilised friction angle (degrees).
fn plane_measures(m: &Measures, (i, j): (usize, usize)) -> [f64; 5] {
    let gamma = m.deformation_gradient[i][j];
    let tau = crate::drive::shear_stress(m, (i, j));
    let sn = m.stress[j][j];
    let ratio = if sn > 0.0 { tau / sn } else { 0.0 };
    let d = m.major_direction;
    let mut angle = d[j].atan2(d[i]).to_degrees();
    if angle <= -90.0 {
        angle += 180.0;
    } else if angle > 90.0 {
        angle -= 180.0;
    }
    let [s1, _, s3] = m.principal;
    let phi = if s1 + s3 > 0.0 { ((s1 - s3) / (s1 + s3)).clamp(-1.0, 1.0).asin().to_degrees() } else { 0.0 };
    [gamma, tau, ratio, angle, phi]
}

impl Row {
    /// The row of stage `stage` (0-based) `st` driven by `drive`, at the measures `m`.
    pub fn of(stage: usize, st: &crate::resolve::Stage, drive: &crate::drive::Drive, m: Measures) -> Self {
        Self { stage, kind: st.kind.name(), m, plane: crate::drive::plane(st), cycle: drive.cycle(st) }
    }

    /// The CSV line (no newline). Numbers are written with Rust's shortest round-trip format.
    pub fn line(&self) -> String {
        let m = &self.m;
        let mut s = String::with_capacity(256);
        let ratio = m.dt_over_dt_crit();
        let sym = |a: usize, b: usize| 0.5 * (m.stress[a][b] + m.stress[b][a]);
        let [gamma, tau, ratio_n, angle, phi] = plane_measures(m, self.plane);
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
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
            ratio,
            m.dt,
            sym(0, 1),
            sym(1, 2),
            sym(0, 2),
            m.principal[0],
            m.principal[1],
            m.principal[2],
            angle,
            gamma,
            tau,
            ratio_n,
            phi,
            self.cycle,
            m.rolling_loss
        );
        s
    }
}

/// What the chart and the stage bookkeeping need of a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// stage index (0-based)
    pub stage: usize,
    /// the step of the row
    pub step: u64,
    /// ε_a
    pub eps_a: f64,
    /// q/p
    pub q_over_p: f64,
    /// ε_v
    pub eps_v: f64,
    /// p
    pub p: f64,
    /// q
    pub q: f64,
    /// γ of the stage's plane
    pub gamma: f64,
    /// τ/σ_n of the stage's plane
    pub tau_over_sigma_n: f64,
}

/// The history: written to disk as it comes, flushed row by row so that a failed run keeps
/// every row it produced, with its text and its points kept in memory (for checkpoints and
/// charts). A resumed run starts from the text of the rows before its checkpoint, and reads its
/// points back from that text (the numbers are written in the shortest form that reads back
/// exactly), so its chart is the chart of the run never interrupted.
#[derive(Debug)]
pub struct History {
    file: std::io::BufWriter<std::fs::File>,
    /// every row so far, as the chart needs it
    pub points: Vec<Point>,
    /// the text written so far
    pub text: String,
}

impl History {
    /// Creates `path` and writes the header, then `previous` (the text of a resumed run).
    pub fn create(path: &std::path::Path, previous: Option<&str>) -> std::io::Result<Self> {
        let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
        let text = match previous {
            Some(t) => t.to_string(),
            None => format!("{HEADER}\n"),
        };
        file.write_all(text.as_bytes())?;
        file.flush()?;
        let points = text.lines().skip(1).filter_map(point).collect();
        Ok(Self { file, points, text })
    }
    /// Appends a row.
    pub fn push(&mut self, row: Row) -> std::io::Result<()> {
        let mut l = row.line();
        l.push('\n');
        self.file.write_all(l.as_bytes())?;
        self.file.flush()?;
        self.text.push_str(&l);
        let m = &row.m;
        let [gamma, _, ratio, _, _] = plane_measures(m, row.plane);
        self.points.push(Point {
            stage: row.stage,
            step: m.step,
            eps_a: m.eps_a,
            q_over_p: m.q_over_p,
            eps_v: m.eps_v,
            p: m.p,
            q: m.q,
            gamma,
            tau_over_sigma_n: ratio,
        });
        Ok(())
    }
}

/// The point of a line of [`HEADER`]'s columns.
fn point(line: &str) -> Option<Point> {
    let v: Vec<&str> = line.split(',').collect();
    Some(Point {
        step: v.first()?.parse().ok()?,
        stage: v.get(2)?.parse().ok()?,
        eps_a: v.get(4)?.parse().ok()?,
        eps_v: v.get(5)?.parse().ok()?,
        q_over_p: v.get(11)?.parse().ok()?,
        p: v.get(9)?.parse().ok()?,
        q: v.get(10)?.parse().ok()?,
        gamma: v.get(31)?.parse().ok()?,
        tau_over_sigma_n: v.get(33)?.parse().ok()?,
    })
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

/// (q/p, ε_v) of the curve `points` (ε_a, q/p, ε_v) at ε_a = `x`: linear between the first two
/// rows that bracket it, in either direction; `None` when none do. A row at `x` itself is taken
/// as it is (q0 + 1·(q1 − q0) may miss q1 by an ulp, and a curve against its own bits must
/// differ by exactly 0).
pub fn value_at(points: &[(f64, f64, f64)], x: f64) -> Option<(f64, f64)> {
    for w in points.windows(2) {
        let (x0, x1) = (w[0].0, w[1].0);
        if (x0 <= x && x <= x1) || (x1 <= x && x <= x0) {
            if x == x1 {
                return Some((w[1].1, w[1].2));
            }
            let t = if x1 != x0 { (x - x0) / (x1 - x0) } else { 0.0 };
            return Some((w[0].1 + t * (w[1].1 - w[0].1), w[0].2 + t * (w[1].2 - w[0].2)));
        }
    }
    None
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
