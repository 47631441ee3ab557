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

use dimdem_core::Measures;

use crate::scene::StageKind;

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

/// γ = F_ij, τ = −σ_ij and τ/σ_n (σ_n = σ_jj; 0 when σ_n ≤ 0) of the plane (i, j) in state `m`.
pub fn shear_of(m: &Measures, (i, j): (usize, usize)) -> [f64; 3] {
    let gamma = m.deformation_gradient[i][j];
    let tau = crate::drive::shear_stress(m, (i, j));
    [gamma, tau, ratio_to_normal(tau, m.stress[j][j])]
}

/// τ/σ_n, 0 when σ_n ≤ 0 (no normal stress to mobilise).
pub fn ratio_to_normal(tau: f64, sigma_n: f64) -> f64 {
    if sigma_n > 0.0 {
        tau / sigma_n
    } else {
        0.0
    }
}

/// The shear-plane columns of a row: γ, τ, τ/σ_n, the angle of σ1 in the plane (degrees) and
/// the mobilised friction angle (degrees).
fn plane_measures(m: &Measures, plane: (usize, usize)) -> [f64; 5] {
    let [gamma, tau, ratio] = shear_of(m, plane);
    let (i, j) = plane;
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

    /// The numeric values of the row, in [`COLUMNS`] order without `kind`: every formula of
    /// a column is here.
    pub fn values(&self) -> [f64; NUMERIC] {
        let m = &self.m;
        let sym = |a: usize, b: usize| 0.5 * (m.stress[a][b] + m.stress[b][a]);
        let [gamma, tau, ratio_n, angle, phi] = plane_measures(m, self.plane);
        [
            m.step as f64,
            m.time,
            self.stage as f64,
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
            m.dt_over_dt_crit(),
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
            f64::from(self.cycle),
            m.rolling_loss,
        ]
    }

    /// The CSV line (no newline). Numbers are written with Rust's shortest round-trip format.
    pub fn line(&self) -> String {
        line_of(self.kind, &self.values())
    }
}

/// The columns of `history.csv`, in order ([`HEADER`] joined by commas).
pub const COLUMNS: [&str; 37] = [
    "step",
    "t",
    "stage",
    "kind",
    "eps_a",
    "eps_v",
    "s11",
    "s22",
    "s33",
    "p",
    "q",
    "q_over_p",
    "ufr",
    "z",
    "z_mech",
    "ke",
    "phi",
    "elastic",
    "work",
    "damping",
    "friction",
    "mindlin",
    "dt_over_dt_crit",
    "dt",
    "s12",
    "s23",
    "s13",
    "sigma1",
    "sigma2",
    "sigma3",
    "major_angle",
    "gamma",
    "tau",
    "tau_over_sigma_n",
    "phi_mob",
    "cycle",
    "rolling",
];

/// The position of the one text column, `kind`, in [`COLUMNS`].
const KIND: usize = 3;

/// The numeric columns of a row: [`COLUMNS`] without `kind`.
pub const NUMERIC: usize = COLUMNS.len() - 1;

/// The CSV line (no newline) of a row of kind `kind` and numeric values `v` (in [`COLUMNS`]
/// order without `kind`): Rust's shortest round-trip form of every number, so that the text
/// reads back to the same bits. `step`, `stage` and `cycle` are whole numbers below 2^53 and
/// print as integers.
fn line_of(kind: &str, v: &[f64; NUMERIC]) -> String {
    let mut s = String::with_capacity(256);
    for (c, x) in v.iter().enumerate() {
        if c > 0 {
            s.push(',');
        }
        if c == KIND {
            let _ = write!(s, "{kind},");
        }
        let _ = write!(s, "{x}");
    }
    s
}

/// The history of a run in memory, one column per numeric column of `history.csv` (units and
/// meaning as the module's docs), in the order the rows were taken.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct History {
    kinds: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl History {
    /// An empty history.
    pub fn new() -> Self {
        Self { kinds: Vec::new(), columns: vec![Vec::new(); NUMERIC] }
    }

    /// The history of a `history.csv` text (its header line first), or the 1-based line that
    /// is not a row of [`COLUMNS`].
    pub fn parse(text: &str) -> Result<Self, usize> {
        let mut lines = text.lines();
        if lines.next() != Some(HEADER) {
            return Err(1);
        }
        let mut h = Self::new();
        for (k, l) in lines.enumerate() {
            let f: Vec<&str> = l.split(',').collect();
            if f.len() != COLUMNS.len() {
                return Err(k + 2);
            }
            let mut v = [0.0; NUMERIC];
            for (slot, x) in v.iter_mut().zip(f.iter().enumerate().filter(|(c, _)| *c != KIND)) {
                *slot = x.1.parse().map_err(|_| k + 2)?;
            }
            h.push_values(f[KIND], &v);
        }
        Ok(h)
    }

    /// Appends a row.
    pub fn push(&mut self, row: &Row) {
        self.push_values(row.kind, &row.values());
    }

    fn push_values(&mut self, kind: &str, v: &[f64; NUMERIC]) {
        self.kinds.push(kind.to_string());
        for (c, x) in self.columns.iter_mut().zip(v) {
            c.push(*x);
        }
    }

    /// Rows so far.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// No row yet.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The column `name` of [`COLUMNS`] (every one but `kind`, which is [`History::kinds`]).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let c = COLUMNS.iter().position(|&n| n == name)?;
        let c = match c {
            KIND => return None,
            c if c > KIND => c - 1,
            c => c,
        };
        self.columns.get(c).map(Vec::as_slice)
    }

    /// Every column by its name in [`COLUMNS`] order (`kind` as [`History::kinds`]), taken out
    /// of the history without a copy.
    pub fn into_columns(self) -> (Vec<String>, Vec<(&'static str, Vec<f64>)>) {
        let names = COLUMNS.iter().enumerate().filter(|&(c, _)| c != KIND).map(|(_, &n)| n);
        (self.kinds, names.zip(self.columns).collect())
    }

    /// The `kind` column: the stage kind of every row.
    pub fn kinds(&self) -> &[String] {
        &self.kinds
    }

    /// The column `name`, for names this module writes (empty if it were not one).
    fn col(&self, name: &str) -> &[f64] {
        self.column(name).unwrap_or(&[])
    }

    /// The CSV line of row `i` (no newline), as `history.csv` holds it.
    pub fn line(&self, i: usize) -> Option<String> {
        let kind = self.kinds.get(i)?;
        let mut v = [0.0; NUMERIC];
        for (x, c) in v.iter_mut().zip(&self.columns) {
            *x = c[i];
        }
        Some(line_of(kind, &v))
    }

    /// The whole `history.csv` text: [`HEADER`] and every row, one a line.
    pub fn to_csv(&self) -> String {
        let mut s = format!("{HEADER}\n");
        for i in 0..self.len() {
            s.push_str(&self.line(i).unwrap_or_default());
            s.push('\n');
        }
        s
    }

    /// The step of the last row.
    pub fn last_step(&self) -> Option<u64> {
        self.col("step").last().map(|&s| s as u64)
    }

    /// The rows of stage `stage` (0-based) as (x, y, z) of the columns named.
    pub fn points(&self, stage: usize, [x, y, z]: [&str; 3]) -> Vec<(f64, f64, f64)> {
        let (s, x, y, z) = (self.col("stage"), self.col(x), self.col(y), self.col(z));
        (0..s.len()).filter(|&i| s[i] == stage as f64).map(|i| (x[i], y[i], z[i])).collect()
    }

    /// (ε_a, q/p, ε_v) of every row, whatever its stage.
    pub fn all_points(&self) -> Vec<(f64, f64, f64)> {
        let (x, y, z) = (self.col("eps_a"), self.col("q_over_p"), self.col("eps_v"));
        (0..x.len()).map(|i| (x[i], y[i], z[i])).collect()
    }

    /// The curve of stage `stage` (0-based; [`crate::scene::Scene::judged_stage`]) of kind
    /// `kind`: its rows as (strain, stress ratio, ε_v) ([`StageKind::curve_columns`]: ε_a and
    /// q/p, or γ and τ/σ_n for simple shear), their largest UFR past a strain of ±0.005, and
    /// the `dt_over_dt_crit` of the history's last row.
    pub fn curve(&self, stage: usize, kind: StageKind) -> ShearCurve {
        let columns = kind.curve_columns();
        let (s, a, u) = (self.col("stage"), self.col(columns[0]), self.col("ufr"));
        let max_ufr =
            (0..s.len()).filter(|&i| s[i] == stage as f64 && a[i].abs() > 0.005).map(|i| u[i]).fold(0.0, f64::max);
        ShearCurve {
            points: self.points(stage, columns),
            max_ufr,
            last_dt_over_dt_crit: self.col("dt_over_dt_crit").last().copied().unwrap_or(0.0),
        }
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
