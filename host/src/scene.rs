//! Scene files (TOML), in SI or dimensionless units, made dimensionless once at the door.
//!
//! Keys (a contract, see the README): `units = "si" | "dimensionless"`; `[material]`
//! `density`, `youngs_modulus` (SI only), `poisson`, `friction`; `[particles]` `count`,
//! `radius_min`, `radius_max` or `distribution`, `seed`, or `packing = "file"` with optional
//! `cell`; `[numerics]` `damping_ratio`, `dt_over_dt_c`, `stability`, `precision`, `math`,
//! `output_every`; `[[stage]]` `kind` and its targets `stress`, `lateral_stress`,
//! `strain_rate`, `until_axial_strain`, `max_steps`, `ufr_below`. Stresses and strain rates
//! are compression-positive.

use std::path::{Path, PathBuf};

use dimdem_core::{
    AxisControl, CellControl, KgPerM3, Material, Meters, Number, Pascals, PerSecond, Scales, StabilityPolicy,
    MAX_STRAIN_PER_STEP,
};
use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// The built-in default scene (also shipped as `scenes/default.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/default.toml");

/// Units of the numbers in a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Units {
    /// Already dimensionless: lengths in L0, times in T0, stresses in E.
    Dimensionless,
    /// SI, converted with these scales (L0 = 2·R_min).
    Si(Scales),
}

/// A size distribution of radii (dimensionless, L0).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Distribution {
    /// Uniform in [min, max].
    Uniform {
        /// R_min
        min: f64,
        /// R_max
        max: f64,
    },
    /// Discrete radii with number fractions.
    Discrete {
        /// radii
        radii: Vec<f64>,
        /// number fractions (normalised)
        fractions: Vec<f64>,
    },
    /// Lognormal by number, truncated to [min, max].
    Lognormal {
        /// median radius
        median: f64,
        /// standard deviation of ln r
        log_sigma: f64,
        /// truncation below
        min: f64,
        /// truncation above
        max: f64,
    },
}

impl Distribution {
    /// Smallest radius the distribution can produce.
    pub fn r_min(&self) -> f64 {
        match self {
            Self::Uniform { min, .. } | Self::Lognormal { min, .. } => *min,
            Self::Discrete { radii, .. } => radii.iter().copied().fold(f64::INFINITY, f64::min),
        }
    }
    /// Largest radius the distribution can produce.
    pub fn r_max(&self) -> f64 {
        match self {
            Self::Uniform { max, .. } | Self::Lognormal { max, .. } => *max,
            Self::Discrete { radii, .. } => radii.iter().copied().fold(0.0, f64::max),
        }
    }
    fn scaled(&self, s: f64) -> Self {
        match self {
            Self::Uniform { min, max } => Self::Uniform { min: min * s, max: max * s },
            Self::Discrete { radii, fractions } => {
                Self::Discrete { radii: radii.iter().map(|r| r * s).collect(), fractions: fractions.clone() }
            }
            Self::Lognormal { median, log_sigma, min, max } => {
                Self::Lognormal { median: median * s, log_sigma: *log_sigma, min: min * s, max: max * s }
            }
        }
    }
}

/// Where the particles come from.
#[derive(Debug, Clone, PartialEq)]
pub enum ParticleSource {
    /// Random loose packing generated in the host.
    Generate {
        /// number of spheres
        count: usize,
        /// radii
        distribution: Distribution,
        /// generator seed
        seed: u64,
        /// solid fraction of the generated loose packing
        solid_fraction: f64,
    },
    /// A packing file (dimdem CSV or Yade text); lengths in the scene's units.
    File {
        /// the file
        path: PathBuf,
        /// cell (scene units) when the file does not state one
        cell: Option<[f64; 3]>,
    },
}

/// Precision of the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// f64
    F64,
    /// f32
    F32,
}

/// Square-root backend of the kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Math {
    /// correctly rounded
    Libm,
    /// ≈ 5 % approximations (f32 only)
    Micromath,
}

/// Numerical choices (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Numerics {
    /// ξ
    pub damping_ratio: f64,
    /// Δt/Δt_c (paper's Δt_c)
    pub dt_over_dt_c: f64,
    /// stability policy
    pub stability: StabilityPolicy,
    /// precision
    pub precision: Precision,
    /// math backend
    pub math: Math,
    /// steps between history rows
    pub output_every: u64,
    /// Verlet skin (L0)
    pub skin: f64,
}

/// The loading path of one stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StageKind {
    /// servo to an isotropic stress
    Isotropic,
    /// axial rate, lateral stress held
    Triaxial,
    /// axial rate, lateral sides at minus half of it
    ConstantVolume,
    /// axial rate, lateral sides fixed
    Oedometric,
    /// fixed cell
    Relax,
}

impl StageKind {
    /// Name as in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Isotropic => "isotropic",
            Self::Triaxial => "triaxial",
            Self::ConstantVolume => "constant_volume",
            Self::Oedometric => "oedometric",
            Self::Relax => "relax",
        }
    }
    /// Shear stages are driven to an axial strain.
    pub fn is_shear(self) -> bool {
        matches!(self, Self::Triaxial | Self::ConstantVolume | Self::Oedometric)
    }
}

/// One stage, dimensionless.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stage {
    /// kind
    pub kind: StageKind,
    /// isotropic target σ̃
    pub stress: f64,
    /// triaxial lateral σ̃
    pub lateral_stress: f64,
    /// ε̇̃ (axial for shear stages, servo maximum for isotropic)
    pub strain_rate: f64,
    /// the servo's largest rate (lateral axes of triaxial stages)
    pub servo_max_rate: f64,
    /// `servo_max_rate` is the triaxial default (10·|strain_rate|, at least 1e-3), not written
    /// in the file: [`Scene::check_rates`] lowers it to what the kernel takes instead of
    /// refusing it
    pub servo_max_rate_default: bool,
    /// target ε_a (shear stages)
    pub until_axial_strain: f64,
    /// step budget
    pub max_steps: u64,
    /// UFR to reach (isotropic, relax)
    pub ufr_below: Option<f64>,
}

impl Stage {
    /// How the stage drives the cell's three axes (the kernel's [`CellControl`]).
    pub fn control(&self) -> CellControl {
        match self.kind {
            StageKind::Isotropic => CellControl::isotropic(self.stress, self.servo_max_rate),
            StageKind::Triaxial => CellControl::triaxial(self.strain_rate, self.lateral_stress, self.servo_max_rate),
            StageKind::ConstantVolume => CellControl::constant_volume(self.strain_rate),
            StageKind::Oedometric => CellControl::oedometric(self.strain_rate),
            StageKind::Relax => CellControl::fixed(),
        }
    }
}

/// A validated, dimensionless scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// file name or "built-in default scene"
    pub source: String,
    /// directory that relative packing paths are resolved against
    pub dir: PathBuf,
    /// units of the file
    pub units: Units,
    /// ν, μ
    pub material: Material,
    /// particles
    pub particles: ParticleSource,
    /// numerics
    pub numerics: Numerics,
    /// stages in order
    pub stages: Vec<Stage>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    units: Option<String>,
    material: Option<RawMaterial>,
    particles: RawParticles,
    numerics: Option<RawNumerics>,
    #[serde(default)]
    stage: Vec<RawStage>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    density: Option<f64>,
    youngs_modulus: Option<f64>,
    poisson: Option<f64>,
    friction: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParticles {
    count: Option<i64>,
    radius_min: Option<f64>,
    radius_max: Option<f64>,
    distribution: Option<String>,
    radii: Option<Vec<f64>>,
    fractions: Option<Vec<f64>>,
    radius_median: Option<f64>,
    log_sigma: Option<f64>,
    seed: Option<i64>,
    solid_fraction: Option<f64>,
    packing: Option<String>,
    cell: Option<Vec<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNumerics {
    damping_ratio: Option<f64>,
    dt_over_dt_c: Option<f64>,
    stability: Option<String>,
    precision: Option<String>,
    math: Option<String>,
    output_every: Option<i64>,
    skin: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStage {
    kind: String,
    stress: Option<f64>,
    lateral_stress: Option<f64>,
    strain_rate: Option<f64>,
    servo_max_rate: Option<f64>,
    until_axial_strain: Option<f64>,
    max_steps: Option<i64>,
    ufr_below: Option<f64>,
}

/// Line (1-based) of `key` inside table `table` (`"stage"` with its index for arrays).
fn locate(text: &str, table: &str, index: usize, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut seen = 0usize;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            current = h.trim().to_string();
            if current == table {
                seen += 1;
            }
            continue;
        }
        if let Some(h) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            current = h.trim().to_string();
            continue;
        }
        let in_table = current == table && (table != "stage" || seen == index + 1);
        if in_table || (table.is_empty() && current.is_empty()) {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim() == key {
                    return Some(n + 1);
                }
            }
        }
    }
    None
}

struct Ctx<'a> {
    file: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn err<T>(&self, table: &str, index: usize, key: &str, msg: impl std::fmt::Display) -> Result<T, InputError> {
        Err(self.error(table, index, key, msg))
    }
    /// `FILE:LINE: [table] `key` msg` (the line where the key is written, when it is).
    fn error(&self, table: &str, index: usize, key: &str, msg: impl std::fmt::Display) -> InputError {
        let shown = if table == "stage" {
            format!("[[stage]] #{} ", index + 1)
        } else if table.is_empty() {
            String::new()
        } else {
            format!("[{table}] ")
        };
        match locate(self.text, table, index, key) {
            Some(line) => InputError(format!("{}:{line}: {shown}`{key}` {msg}", self.file)),
            None => InputError(format!("{}: {shown}`{key}` {msg}", self.file)),
        }
    }
    fn positive(&self, table: &str, i: usize, key: &str, v: Option<f64>) -> Result<Option<f64>, InputError> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                self.err(table, i, key, format!("= {}: must be a finite number > 0", Number(x)))
            }
            v => Ok(v),
        }
    }
    fn require(&self, table: &str, i: usize, key: &str, v: Option<f64>) -> Result<f64, InputError> {
        match self.positive(table, i, key, v)? {
            Some(x) => Ok(x),
            None => self.err(table, i, key, "is required: a finite number > 0"),
        }
    }
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let text = crate::error::read_input(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::parse(&text, &path.display().to_string(), dir)
    }

    /// The built-in default scene.
    pub fn default_scene() -> Self {
        Self::parse(DEFAULT_SCENE, "built-in default scene", PathBuf::from("."))
            .expect("the built-in default scene is valid (a unit test checks it)")
    }

    /// Parses and validates TOML `text` read from `file`.
    pub fn parse(text: &str, file: &str, dir: PathBuf) -> Result<Self, InputError> {
        let raw: RawScene = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            let msg = e.message().replace('\n', " ");
            match line {
                Some(l) => InputError(format!("{file}:{l}: {msg}")),
                None => InputError(format!("{file}: {msg}")),
            }
        })?;
        let c = Ctx { file, text };
        let m = raw.material.unwrap_or_default();
        let units = match raw.units.as_deref().unwrap_or("dimensionless") {
            "dimensionless" => {
                for (k, v) in [("density", m.density), ("youngs_modulus", m.youngs_modulus)] {
                    if v.is_some() {
                        return c.err(
                            "material",
                            0,
                            k,
                            "has no meaning with units = \"dimensionless\" (rho = E = 1); use units = \"si\"",
                        );
                    }
                }
                None
            }
            "si" => Some((
                c.require("material", 0, "density", m.density)?,
                c.require("material", 0, "youngs_modulus", m.youngs_modulus)?,
            )),
            other => return c.err("", 0, "units", format!("= \"{other}\": allowed \"si\" or \"dimensionless\"")),
        };
        let material = Material { poisson: m.poisson.unwrap_or(0.3), friction: m.friction.unwrap_or(0.5) };
        if !(material.poisson.is_finite() && material.poisson > -1.0 && material.poisson < 0.5) {
            return c.err(
                "material",
                0,
                "poisson",
                format!("= {}: allowed -1 < poisson < 0.5", Number(material.poisson)),
            );
        }
        if !(material.friction.is_finite() && material.friction >= 0.0) {
            return c.err("material", 0, "friction", format!("= {}: allowed friction >= 0", Number(material.friction)));
        }

        // particles (in file units first)
        let p = &raw.particles;
        let source_units;
        let particles = if let Some(pk) = &p.packing {
            for (k, set) in [
                ("count", p.count.is_some()),
                ("radius_min", p.radius_min.is_some()),
                ("distribution", p.distribution.is_some()),
            ] {
                if set {
                    return c.err(
                        "particles",
                        0,
                        k,
                        "cannot be combined with `packing` (the file gives the particles)",
                    );
                }
            }
            let cell = match &p.cell {
                None => None,
                Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite() && *x > 0.0) => Some([v[0], v[1], v[2]]),
                Some(v) => {
                    return c.err(
                        "particles",
                        0,
                        "cell",
                        format!("= {v:?}: must be [lx, ly, lz], three finite numbers > 0"),
                    )
                }
            };
            source_units = None;
            ParticleSource::File { path: PathBuf::from(pk), cell }
        } else {
            let count = match p.count {
                Some(n) if n >= 2 => n as usize,
                Some(n) => return c.err("particles", 0, "count", format!("= {n}: at least 2 spheres")),
                None => return c.err("particles", 0, "count", "is required (or give `packing = \"file\"`)"),
            };
            let dist = match p.distribution.as_deref().unwrap_or("uniform") {
                "uniform" => {
                    let min = c.require("particles", 0, "radius_min", p.radius_min)?;
                    let max = c.positive("particles", 0, "radius_max", p.radius_max)?.unwrap_or(min);
                    if max < min {
                        return c.err(
                            "particles",
                            0,
                            "radius_max",
                            format!("= {}: must be >= radius_min = {}", Number(max), Number(min)),
                        );
                    }
                    Distribution::Uniform { min, max }
                }
                "discrete" => {
                    let radii = p.radii.clone().unwrap_or_default();
                    let fr = p.fractions.clone().unwrap_or_else(|| vec![1.0; radii.len()]);
                    if radii.is_empty() || radii.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
                        return c.err("particles", 0, "radii", "must be a non-empty list of finite radii > 0");
                    }
                    if fr.len() != radii.len()
                        || fr.iter().any(|f| !(f.is_finite() && *f >= 0.0))
                        || fr.iter().sum::<f64>() <= 0.0
                    {
                        return c.err(
                            "particles",
                            0,
                            "fractions",
                            "must list one number fraction >= 0 per radius, not all 0",
                        );
                    }
                    let s: f64 = fr.iter().sum();
                    Distribution::Discrete { radii, fractions: fr.iter().map(|f| f / s).collect() }
                }
                "lognormal" => {
                    let median = c.require("particles", 0, "radius_median", p.radius_median)?;
                    let log_sigma = c.require("particles", 0, "log_sigma", p.log_sigma)?;
                    let min = c.require("particles", 0, "radius_min", p.radius_min)?;
                    let max = c.require("particles", 0, "radius_max", p.radius_max)?;
                    if !(min <= median && median <= max) {
                        return c.err("particles", 0, "radius_median", "must lie within [radius_min, radius_max]");
                    }
                    Distribution::Lognormal { median, log_sigma, min, max }
                }
                other => {
                    return c.err(
                        "particles",
                        0,
                        "distribution",
                        format!("= \"{other}\": allowed \"uniform\", \"discrete\", \"lognormal\""),
                    )
                }
            };
            let ratio = dist.r_max() / dist.r_min();
            if ratio > dimdem_core::MAX_SIZE_RATIO {
                return c.err(
                    "particles",
                    0,
                    "radius_max",
                    format!("gives a size ratio {}: at most {}", Number(ratio), dimdem_core::MAX_SIZE_RATIO),
                );
            }
            let seed = match p.seed {
                Some(s) if s >= 0 => s as u64,
                Some(s) => return c.err("particles", 0, "seed", format!("= {s}: must be >= 0")),
                None => 1,
            };
            let phi = p.solid_fraction.unwrap_or(0.3);
            if !(phi > 0.0 && phi <= 0.35) {
                return c.err(
                    "particles",
                    0,
                    "solid_fraction",
                    format!("= {}: a generated loose packing needs 0 < solid_fraction <= 0.35", Number(phi)),
                );
            }
            source_units = Some(dist.r_min());
            ParticleSource::Generate { count, distribution: dist, seed, solid_fraction: phi }
        };

        // scales: L0 = 2 R_min; for a packing file R_min is known only after reading it,
        // so SI scenes with packings take L0 from the file later (see `with_packing_r_min`)
        let units = match (units, source_units) {
            (None, _) => Units::Dimensionless,
            (Some((rho, e)), Some(r_min)) => Units::Si(
                Scales::with_default_l0(KgPerM3(rho), Pascals(e), Meters(r_min))
                    .map_err(|e| InputError(format!("{file}: {e}")))?,
            ),
            (Some((rho, e)), None) => Units::Si(
                // provisional L0 = 1 m, replaced once the packing's R_min is known
                Scales::new(KgPerM3(rho), Pascals(e), Meters(1.0)).map_err(|e| InputError(format!("{file}: {e}")))?,
            ),
        };
        let particles = match (particles, units) {
            (ParticleSource::Generate { count, distribution, seed, solid_fraction }, Units::Si(s)) => {
                ParticleSource::Generate {
                    count,
                    distribution: distribution.scaled(1.0 / s.l0().0),
                    seed,
                    solid_fraction,
                }
            }
            (p, _) => p,
        };

        let n = raw.numerics.unwrap_or_default();
        let damping_ratio = n.damping_ratio.unwrap_or(0.1);
        if !(damping_ratio.is_finite() && damping_ratio >= 0.0) {
            return c.err("numerics", 0, "damping_ratio", format!("= {}: must be >= 0", Number(damping_ratio)));
        }
        let dt_over_dt_c = c.positive("numerics", 0, "dt_over_dt_c", n.dt_over_dt_c)?.unwrap_or(0.3);
        let stability = match n.stability.as_deref().unwrap_or("paper") {
            "paper" => StabilityPolicy::Paper,
            "rigorous" => StabilityPolicy::Rigorous,
            o => return c.err("numerics", 0, "stability", format!("= \"{o}\": allowed \"paper\" or \"rigorous\"")),
        };
        if stability == StabilityPolicy::Paper && dt_over_dt_c > 1.0 {
            return c.err(
                "numerics",
                0,
                "dt_over_dt_c",
                format!("= {}: exceeds the paper's stability bound dt_c = 2 R_min sqrt(rho/E) (allowed <= 1 with stability = \"paper\"; \"rigorous\" checks the contacts instead)", Number(dt_over_dt_c)),
            );
        }
        let precision = match n.precision.as_deref().unwrap_or("f64") {
            "f64" => Precision::F64,
            "f32" => Precision::F32,
            o => return c.err("numerics", 0, "precision", format!("= \"{o}\": allowed \"f64\" or \"f32\"")),
        };
        let math = match n.math.as_deref().unwrap_or("libm") {
            "libm" => Math::Libm,
            "micromath" => Math::Micromath,
            o => return c.err("numerics", 0, "math", format!("= \"{o}\": allowed \"libm\" or \"micromath\"")),
        };
        if math == Math::Micromath && precision == Precision::F64 {
            return c.err("numerics", 0, "math", "= \"micromath\" needs precision = \"f32\" (micromath is f32 only)");
        }
        let output_every = match n.output_every {
            Some(k) if k >= 1 => k as u64,
            Some(k) => return c.err("numerics", 0, "output_every", format!("= {k}: must be >= 1")),
            None => 100,
        };
        let skin = c.positive("numerics", 0, "skin", n.skin)?.unwrap_or(0.1);
        let numerics = Numerics { damping_ratio, dt_over_dt_c, stability, precision, math, output_every, skin };

        if raw.stage.is_empty() {
            return c.err("", 0, "stage", "list is empty: give at least one [[stage]]");
        }
        let (stress_f, rate_f) = match units {
            Units::Dimensionless => (1.0, 1.0),
            Units::Si(s) => (1.0 / s.youngs_modulus().0, s.t0().0),
        };
        let mut stages = Vec::new();
        let mut last_stress = None;
        for (i, s) in raw.stage.iter().enumerate() {
            let kind = match s.kind.as_str() {
                "isotropic" => StageKind::Isotropic,
                "triaxial" => StageKind::Triaxial,
                "constant_volume" => StageKind::ConstantVolume,
                "oedometric" => StageKind::Oedometric,
                "relax" => StageKind::Relax,
                o => {
                    return c.err(
                        "stage",
                        i,
                        "kind",
                        format!("= \"{o}\": allowed isotropic, triaxial, constant_volume, oedometric, relax"),
                    )
                }
            };
            let max_steps = match s.max_steps {
                Some(k) if k >= 1 => k as u64,
                Some(k) => return c.err("stage", i, "max_steps", format!("= {k}: must be >= 1")),
                None => 10_000_000,
            };
            let ufr_below = match s.ufr_below {
                Some(u) if !(u.is_finite() && u > 0.0 && u < 1.0) => {
                    return c.err("stage", i, "ufr_below", format!("= {}: allowed 0 < ufr_below < 1", Number(u)))
                }
                u => u,
            };
            let finite = |key: &str, v: Option<f64>| -> Result<Option<f64>, InputError> {
                match v {
                    Some(x) if !x.is_finite() => c.err("stage", i, key, "must be a finite number"),
                    v => Ok(v),
                }
            };
            let mut st = Stage {
                kind,
                stress: 0.0,
                lateral_stress: 0.0,
                strain_rate: 0.0,
                servo_max_rate: 1e-3,
                servo_max_rate_default: false,
                until_axial_strain: 0.0,
                max_steps,
                ufr_below,
            };
            let servo = c.positive("stage", i, "servo_max_rate", s.servo_max_rate)?.map(|r| r * rate_f);
            match kind {
                StageKind::Isotropic => {
                    st.stress = c.require("stage", i, "stress", s.stress)? * stress_f;
                    st.strain_rate = c.positive("stage", i, "strain_rate", s.strain_rate)?.map_or(1e-3, |r| r * rate_f);
                    st.servo_max_rate = st.strain_rate;
                    st.ufr_below = Some(ufr_below.unwrap_or(0.01));
                    last_stress = Some(st.stress);
                }
                StageKind::Triaxial | StageKind::ConstantVolume | StageKind::Oedometric => {
                    let rate = finite("strain_rate", s.strain_rate)?;
                    st.strain_rate =
                        match rate {
                            Some(r) if r != 0.0 => r * rate_f,
                            _ => return c.err(
                                "stage",
                                i,
                                "strain_rate",
                                "is required for a shear stage: a finite, non-zero axial rate (compression positive)",
                            ),
                        };
                    let until = finite("until_axial_strain", s.until_axial_strain)?;
                    st.until_axial_strain = match until {
                        Some(e) if e != 0.0 && e.signum() == st.strain_rate.signum() && e.abs() < 1.0 => e,
                        Some(e) => {
                            return c.err(
                                "stage",
                                i,
                                "until_axial_strain",
                                format!("= {}: must have the sign of strain_rate and |e| < 1", Number(e)),
                            )
                        }
                        None => return c.err("stage", i, "until_axial_strain", "is required for a shear stage"),
                    };
                    if kind == StageKind::Triaxial {
                        st.lateral_stress = match c.positive("stage", i, "lateral_stress", s.lateral_stress)? {
                            Some(x) => x * stress_f,
                            None => match last_stress {
                                Some(x) => x,
                                None => {
                                    return c.err(
                                        "stage",
                                        i,
                                        "lateral_stress",
                                        "is required (no earlier isotropic stage to take it from)",
                                    )
                                }
                            },
                        };
                        st.servo_max_rate = servo.unwrap_or((10.0 * st.strain_rate.abs()).max(1e-3));
                        st.servo_max_rate_default = servo.is_none();
                    }
                }
                StageKind::Relax => {
                    if s.max_steps.is_none() && ufr_below.is_none() {
                        return c.err("stage", i, "max_steps", "is required for a relax stage (or give ufr_below)");
                    }
                }
            }
            if let Some(r) = servo {
                if kind != StageKind::Triaxial {
                    st.servo_max_rate = r;
                }
            }
            for (key, present, allowed) in [
                ("stress", s.stress.is_some(), kind == StageKind::Isotropic),
                ("lateral_stress", s.lateral_stress.is_some(), kind == StageKind::Triaxial),
                ("until_axial_strain", s.until_axial_strain.is_some(), kind.is_shear()),
                ("strain_rate", s.strain_rate.is_some(), kind != StageKind::Relax),
            ] {
                if present && !allowed {
                    return c.err("stage", i, key, format!("has no meaning in a `{}` stage", kind.name()));
                }
            }
            stages.push(st);
        }
        Ok(Self { source: file.to_string(), dir, units, material, particles, numerics, stages })
    }

    /// For an SI scene with a packing file: the scales with L0 = 2·R_min of the packing.
    pub fn with_packing_r_min(&mut self, r_min_si: f64) -> Result<(), InputError> {
        if let Units::Si(s) = self.units {
            let new = Scales::with_default_l0(s.density(), s.youngs_modulus(), Meters(r_min_si))
                .map_err(|e| InputError(format!("{}: {e}", self.source)))?;
            // stage rates were converted with the provisional T0: rescale to the new T0
            let f = new.t0().0 / s.t0().0;
            for st in &mut self.stages {
                st.strain_rate *= f;
                st.servo_max_rate *= f;
            }
            self.units = Units::Si(new);
        }
        Ok(())
    }

    /// Checks every stage's strain rates against the kernel's limit of
    /// [`MAX_STRAIN_PER_STEP`] per step at the step `dt` (T0), before any step is taken: a rate
    /// written in the file (`text`) beyond it is refused, naming the file, line and key, in the
    /// file's units; the triaxial servo's default largest rate is lowered to the limit.
    pub fn check_rates(&mut self, text: &str, dt: f64) -> Result<(), InputError> {
        let limit = MAX_STRAIN_PER_STEP / dt;
        let c = Ctx { file: &self.source, text };
        let (per, unit) = match self.units {
            Units::Dimensionless => (1.0, "per T0"),
            Units::Si(s) => (1.0 / s.t0().0, "1/s"),
        };
        for (i, st) in self.stages.iter_mut().enumerate() {
            let refuse = |key: &str, r: f64| {
                c.error(
                    "stage",
                    i,
                    key,
                    format!(
                        "= {} {unit}: moves the cell by {} per step at dt = {} T0; the kernel takes at most {MAX_STRAIN_PER_STEP} per step (|rate| <= {} {unit})",
                        Number(r * per),
                        Number(r.abs() * dt),
                        Number(dt),
                        Number(limit * per)
                    ),
                )
            };
            // the rates the stage's control applies, axis by axis, as the kernel will see them:
            // fixed rates all follow `strain_rate`; a servo's largest rate is `strain_rate` for
            // an isotropic stage and `servo_max_rate` otherwise
            let axes = st.control().axes;
            if axes.iter().any(|a| matches!(a, AxisControl::Rate(r) if r.abs() > limit)) {
                return Err(refuse("strain_rate", st.strain_rate));
            }
            for axis in axes {
                if let AxisControl::Stress { max_rate, .. } = axis {
                    if max_rate <= limit {
                        continue;
                    }
                    if st.servo_max_rate_default {
                        st.servo_max_rate = limit;
                    } else {
                        let key = if st.kind == StageKind::Isotropic { "strain_rate" } else { "servo_max_rate" };
                        return Err(refuse(key, max_rate));
                    }
                }
            }
        }
        Ok(())
    }

    /// Length factor from file units to L0.
    pub fn length_factor(&self) -> f64 {
        match self.units {
            Units::Dimensionless => 1.0,
            Units::Si(s) => 1.0 / s.l0().0,
        }
    }

    /// The physical rate of a dimensionless rate, when the scene has SI units.
    pub fn rate_si(&self, r: f64) -> Option<PerSecond> {
        match self.units {
            Units::Dimensionless => None,
            Units::Si(s) => Some(s.rate_si(r)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> Result<Scene, InputError> {
        Scene::parse(t, "s.toml", PathBuf::new())
    }

    const OK: &str = "units = \"dimensionless\"\n[particles]\ncount = 10\nradius_min = 0.5\nradius_max = 0.75\n[[stage]]\nkind = \"isotropic\"\nstress = 1e-4\n";

    #[test]
    fn default_scene_is_valid() {
        let s = Scene::default_scene();
        assert_eq!(s.stages.len(), 2);
        assert!(matches!(s.particles, ParticleSource::Generate { count: 1000, .. }));
    }

    #[test]
    fn rates_beyond_the_kernel_limit_are_refused_where_written_and_defaults_lowered() {
        // dt = 0.5 T0: the kernel takes |rate|·dt <= 0.01, so |rate| <= 0.02 per T0
        let dt = 0.5;
        let shear = "[[stage]]\nkind = \"triaxial\"\nstrain_rate = RATE\nuntil_axial_strain = 0.1\n";
        // (scene text, Ok(lowered servo rate of the last stage) or Err(message fragment))
        let table: Vec<(String, Result<f64, &str>)> = vec![
            (OK.to_string(), Ok(1e-3)),
            (
                OK.replace("stress = 1e-4", "stress = 1e-4\nstrain_rate = 0.03"),
                Err("s.toml:9: [[stage]] #1 `strain_rate` = 0.03 per T0: moves the cell by 0.015 per step"),
            ),
            (OK.to_string() + &shear.replace("RATE", "0.019"), Ok(0.02)),
            (
                OK.to_string() + &shear.replace("RATE", "-0.021").replace("= 0.1", "= -0.1"),
                Err("#2 `strain_rate` = -0.021 per T0"),
            ),
            (
                OK.to_string() + &shear.replace("RATE", "1e-3") + "servo_max_rate = 0.05\n",
                Err("#2 `servo_max_rate` = 0.05 per T0"),
            ),
            (OK.to_string() + &shear.replace("RATE", "1e-3") + "servo_max_rate = 0.02\n", Ok(0.02)),
        ];
        for (text, want) in table {
            let mut sc = parse(&text).expect(&text);
            match (sc.check_rates(&text, dt), want) {
                (Ok(()), Ok(servo)) => assert_eq!(sc.stages.last().map(|s| s.servo_max_rate), Some(servo), "{text}"),
                (Err(e), Err(frag)) => {
                    assert!(e.0.contains(frag), "{:?} does not contain {frag:?}", e.0);
                    assert!(e.0.contains("at most 0.01 per step (|rate| <= 0.02 per T0)"), "{:?}", e.0);
                }
                (r, w) => panic!("{text}: {r:?}, expected {w:?}"),
            }
        }
    }

    #[test]
    fn bad_inputs_name_the_file_line_and_key() {
        // (scene text, expected fragment of the one-line message)
        let table: &[(&str, &str)] = &[
            (
                "units = \"imperial\"\n[particles]\ncount=2\nradius_min=1\n[[stage]]\nkind=\"relax\"\nmax_steps=1",
                "s.toml:1: `units` = \"imperial\"",
            ),
            (&OK.replace("radius_min = 0.5", "radius_min = -0.5"), "s.toml:4: [particles] `radius_min` = -0.5"),
            (
                &OK.replace("[particles]", "[material]\npoisson = 0.5\n[particles]"),
                "s.toml:3: [material] `poisson` = 0.5: allowed -1 < poisson < 0.5",
            ),
            (&OK.replace("[particles]", "[material]\ndensity = 2500.0\n[particles]"), "`density` has no meaning"),
            (&OK.replace("stress = 1e-4", "stress = 0.0"), "s.toml:8: [[stage]] #1 `stress` = 0"),
            (&OK.replace("kind = \"isotropic\"", "kind = \"shear\""), "allowed isotropic, triaxial"),
            (&(OK.to_string() + "[numerics]\ndt_over_dt_c = 1.5\n"), "exceeds the paper's stability bound"),
            (&(OK.to_string() + "[numerics]\nfoo = 1\n"), "s.toml:10: unknown field `foo`"),
            (&OK.replace("radius_max = 0.75", "radius_max = 3.0"), "size ratio 6"),
            ("[particles\n", "s.toml:1:"),
            (&(OK.to_string() + "[numerics]\nmath = \"micromath\"\n"), "needs precision = \"f32\""),
        ];
        for (text, want) in table {
            let e = parse(text).expect_err(text);
            assert!(e.0.contains(want), "{:?} does not contain {want:?}", e.0);
            assert!(!e.0.contains('\n'), "one line: {:?}", e.0);
        }
    }

    #[test]
    fn si_scene_is_made_dimensionless() {
        let t = "units = \"si\"\n[material]\ndensity = 2500.0\nyoungs_modulus = 70e9\n[particles]\ncount = 10\nradius_min = 0.5e-3\nradius_max = 0.75e-3\n[[stage]]\nkind = \"isotropic\"\nstress = 7e6\nstrain_rate = 5291.0\n";
        let s = parse(t).unwrap();
        let Units::Si(sc) = s.units else { panic!() };
        assert!((sc.l0().0 - 1e-3).abs() < 1e-18);
        assert!((s.stages[0].stress - 1e-4).abs() < 1e-18);
        // 5291/s · T0 (1.8898e-7 s) ≈ 1e-3
        assert!((s.stages[0].strain_rate - 5291.0 * sc.t0().0).abs() < 1e-15);
        let ParticleSource::Generate { distribution: Distribution::Uniform { min, max }, .. } = s.particles else {
            panic!()
        };
        assert!((min - 0.5).abs() < 1e-12 && (max - 0.75).abs() < 1e-12);
    }
}
