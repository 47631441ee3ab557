//! Scene files (TOML) as written: their keys, read by serde into typed stages, and checked
//! where they are written (`FILE:LINE: [table] \`key\` …`). A [`Scene`] stays in the file's
//! units; [`crate::resolve`] turns it, with its particles, into the dimensionless values a run
//! uses, in one place.
//!
//! Keys (a contract, see the README): `units = "si" | "dimensionless"`; `[material]`
//! `density`, `youngs_modulus` (SI only), `poisson`, `friction`, `rolling_friction`, `restitution`;
//! `[particles]` `count`,
//! `radius_min`, `radius_max` or `distribution` with its keys, `seed`, `solid_fraction`, or
//! `packing = "file"` with `cell` (when the file states none) and `packing_scale`;
//! `[numerics]` `damping_ratio`, `dt_over_dt_c`, `stability`, `precision`, `math`,
//! `output_every`, `skin`; `[[stage]]` `kind` and the keys of that kind ([`StageSpec`]).
//! Stresses and strain rates are compression-positive.
//!
//! By concern: `schema` holds the keys (serde), `stage_spec` what a stage as written says and
//! the transformations of derived scenes, `check` the checks of every key where it is written,
//! `locate` the lines of keys and one-line serde errors; this module the [`Scene`] they build.

use std::path::{Path, PathBuf};

use dimdem_core::{
    ConfigError, Damping, KgPerM3, Material, Meters, Number, Params, Pascals, Scales, StabilityPolicy, TimeStep,
};
use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::packing::{Distribution, DistributionKeys};

/// The built-in default scene (also shipped as `scenes/default.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../../scenes/default.toml");

mod check;
mod locate;
mod schema;
mod stage_spec;

pub use locate::Key;
use locate::{locate, serde_error, stage_error};
pub use schema::*;

/// Where the particles come from (lengths in the file's units).
#[derive(Debug, Clone, PartialEq)]
pub enum ParticleSource {
    /// A random loose packing generated in the host.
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
    /// A packing file (dimdem CSV or Yade text).
    File {
        /// the file, as written (relative to the scene's directory)
        path: PathBuf,
        /// cell when the file does not state one
        cell: Option<[f64; 3]>,
        /// the file's lengths times this are in the scene's units
        scale: f64,
    },
}

/// Numerical choices, defaults applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Numerics {
    /// ξ (of every stage that does not give its own)
    pub damping_ratio: f64,
    /// the damping acts on the spins too
    pub damp_rotations: bool,
    /// Cundall's local damping α_l (of every stage that does not give its own; 0: none)
    pub local_damping: f64,
    /// Δt/Δt_c (paper's Δt_c) of a fixed step; for an adaptive one, the step it is compared
    /// with (0.3)
    pub dt_over_dt_c: f64,
    /// the step as the kernel takes it
    pub time_step: TimeStep,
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
    /// VTK snapshots every K steps (`[output] vtk_every`)
    pub vtk_every: Option<u64>,
}

/// A checked scene, in the file's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// file name, "built-in default scene", or what it was derived from and how
    pub source: String,
    /// directory that relative packing paths are resolved against
    pub dir: PathBuf,
    /// the TOML text the scene was read from (stored in checkpoints, used for locations)
    pub text: String,
    /// written by the program ([`Self::derive`]), not read from a file: its messages name no
    /// line, since the user has no such text
    pub derived: bool,
    /// the keys as written
    pub keys: SceneKeys,
    /// ν, μ
    pub material: Material,
    /// ρ and E of an SI scene
    pub si: Option<(f64, f64)>,
    /// the particles
    pub particles: ParticleSource,
    /// the numerics
    pub numerics: Numerics,
}

impl Scene {
    /// Reads and checks a scene file.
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

    /// The error at `key`, with the line where it is written when it is.
    pub fn error(&self, key: Key<'_>, msg: impl std::fmt::Display) -> InputError {
        InputError::at(&self.source, self.line_of(key), Some(key.shown()), msg)
    }

    /// The line where `key` is written (none in a derived scene, whose text the user has not).
    fn line_of(&self, key: Key<'_>) -> Option<usize> {
        if self.derived {
            None
        } else {
            locate(&self.text, key.table, key.index, key.key)
        }
    }

    /// A derived scene: these keys changed by `change`, written as TOML and read back, so it
    /// is checked as a file is and its messages point into its own text. `how` says what was
    /// derived ("density scaling rho -> 4 rho") and becomes part of its `source`.
    pub fn derive(&self, how: &str, change: impl FnOnce(&mut SceneKeys)) -> Result<Self, InputError> {
        let mut keys = self.keys.clone();
        change(&mut keys);
        let text = toml::to_string(&keys).map_err(|e| InputError::at(&self.source, None, None, e))?;
        Self::parse_as(&text, &format!("{} ({how})", self.source), self.dir.clone(), true)
    }

    /// Parses and checks TOML `text` read from `file`.
    pub fn parse(text: &str, file: &str, dir: PathBuf) -> Result<Self, InputError> {
        Self::parse_as(text, file, dir, false)
    }

    /// [`Self::parse`], or the text of a derived scene (`derived`: its messages name no line).
    pub fn parse_text(text: &str, file: &str, dir: PathBuf, derived: bool) -> Result<Self, InputError> {
        Self::parse_as(text, file, dir, derived)
    }

    fn parse_as(text: &str, file: &str, dir: PathBuf, derived: bool) -> Result<Self, InputError> {
        let keys: SceneKeys =
            toml::from_str(text).map_err(|e| stage_error(text, file).unwrap_or_else(|| serde_error(text, file, &e)))?;
        let mut sc = Self {
            source: file.to_string(),
            dir,
            text: text.to_string(),
            derived,
            material: Material::default(),
            si: None,
            particles: ParticleSource::File { path: PathBuf::new(), cell: None, scale: 1.0 },
            numerics: Numerics {
                damping_ratio: 0.0,
                damp_rotations: false,
                local_damping: 0.0,
                dt_over_dt_c: 0.0,
                time_step: TimeStep::FractionOfPaper(0.0),
                stability: StabilityPolicy::Paper,
                precision: Precision::F64,
                math: Math::Libm,
                output_every: 1,
                skin: 0.0,
                vtk_every: None,
            },
            keys,
        };
        sc.check()?;
        Ok(sc)
    }

    /// The stage whose curve a run is judged by (0-based): the last axial shear stage (by q/p
    /// against ε_a), else the last simple shear stage (by τ/σ_n against γ), else the last
    /// stage.
    pub fn judged_stage(&self) -> usize {
        let st = &self.keys.stages;
        st.iter()
            .rposition(|s| s.kind().is_shear())
            .or_else(|| st.iter().rposition(|s| s.kind() == StageKind::SimpleShear))
            .unwrap_or(st.len().saturating_sub(1))
    }
    /// The kind of [`Self::judged_stage`] (isotropic for a scene without stages).
    pub fn judged_kind(&self) -> StageKind {
        self.keys.stages.get(self.judged_stage()).map_or(StageKind::Isotropic, StageSpec::kind)
    }

    /// The kernel's parameters this scene gives: ν, μ, ξ, the step (a fraction of the paper's
    /// Δt_c, or adaptive), the policy and the skin (the kernel resolves α̃ and Δt̃ from its
    /// particles).
    pub fn params(&self) -> Params {
        let n = &self.numerics;
        Params {
            material: self.material,
            damping: Damping::Ratio(n.damping_ratio),
            damp_rotations: n.damp_rotations,
            local_damping: n.local_damping,
            time_step: n.time_step,
            policy: n.stability,
            skin: n.skin,
            ..Params::default()
        }
    }

    /// The scales of an SI scene whose smallest radius is `r_min` (m): L0 = 2·R_min; `None`
    /// for a dimensionless scene.
    pub fn scales(&self, r_min: f64) -> Result<Option<Scales>, InputError> {
        match self.si {
            None => Ok(None),
            Some((rho, e)) => Scales::with_default_l0(KgPerM3(rho), Pascals(e), Meters(r_min))
                .map(Some)
                .map_err(|e| InputError::at(&self.source, None, None, e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_in_a_later_stage_names_its_line_stage_and_key() {
        let text = "[particles]\ncount = 10\nradius_min = 0.5\nradius_max = 0.75\n\n[[stage]]\nkind = \"isotropic\"\n\
                    stress = 1e-4\n\n[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-5\nuntil_axial_strain = 0.1\n\
                    lateral_stres = 1e-4\n";
        let e = parse(text).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:14: [[stage]] #2 `lateral_stres`: unknown field `lateral_stres`"), "{e}");
        let e = parse(&text.replace("lateral_stres = 1e-4", "lateral_stress = \"1e-4\"")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:14: [[stage]] #2 `lateral_stress`: invalid type: string"), "{e}");
        let e = parse(&text.replace("lateral_stres = 1e-4", "cycles = 1.5")).unwrap_err().to_string();
        assert!(e.starts_with("s.toml:14: [[stage]] #2 `cycles`: invalid type"), "{e}");
    }

    fn parse(t: &str) -> Result<Scene, InputError> {
        Scene::parse(t, "s.toml", PathBuf::new())
    }

    const OK: &str = "units = \"dimensionless\"\n[particles]\ncount = 10\nradius_min = 0.5\nradius_max = 0.75\n[[stage]]\nkind = \"isotropic\"\nstress = 1e-4\n";

    #[test]
    fn default_scene_is_valid() {
        let s = Scene::default_scene();
        assert_eq!(s.keys.stages.len(), 2);
        assert!(matches!(s.particles, ParticleSource::Generate { count: 1000, .. }));
    }

    #[test]
    fn bad_inputs_name_the_file_line_and_key() {
        // (scene text, expected fragment of the one-line message)
        let shear = "[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-5\nuntil_axial_strain = 0.1\n";
        let table: &[(&str, &str)] = &[
            (
                "units = \"imperial\"\n[particles]\ncount=2\nradius_min=1\n[[stage]]\nkind=\"relax\"\nmax_steps=1",
                "s.toml:1: `units`: unknown variant `imperial`",
            ),
            (&OK.replace("radius_min = 0.5", "radius_min = -0.5"), "s.toml:4: [particles] `radius_min` = -0.5"),
            (
                &OK.replace("[particles]", "[material]\npoisson = 0.5\n[particles]"),
                "s.toml:3: [material] `poisson` = 0.5 is out of range: allowed -1 to 0.5",
            ),
            (
                &OK.replace("[particles]", "[material]\nfriction = -1\n[particles]"),
                "s.toml:3: [material] `friction` = -1 is out of range",
            ),
            (
                &OK.replace("[particles]", "[material]\nrolling_friction = -0.1\n[particles]"),
                "s.toml:3: [material] `rolling_friction` = -0.1 is out of range",
            ),
            (
                &OK.replace("[particles]", "[material]\nrestitution = 0\n[particles]"),
                "s.toml:3: [material] `restitution` = 0 is out of range: allowed 0 to 1",
            ),
            (
                &OK.replace("[particles]", "[material]\nrestitution = 1.5\n[particles]"),
                "s.toml:3: [material] `restitution` = 1.5 is out of range: allowed 0 to 1",
            ),
            (
                &OK.replace("[particles]", "[material]\nfriction = 0\nrolling_friction = 0.1\n[particles]"),
                "s.toml:4: [material] `rolling_friction` > 0 needs friction > 0",
            ),
            (&OK.replace("[particles]", "[material]\ndensity = 2500.0\n[particles]"), "`density` has no meaning"),
            (&OK.replace("stress = 1e-4", "stress = 0.0"), "s.toml:8: [[stage]] #1 `stress` = 0"),
            (&OK.replace("kind = \"isotropic\"", "kind = \"shear\""), "unknown variant `shear`"),
            (
                &(OK.to_string() + "[numerics]\ndt_over_dt_c = 1.5\n"),
                "s.toml:10: [numerics] `dt_over_dt_c` = 1.5: exceeds the paper's stability bound",
            ),
            (
                &(OK.to_string() + "[numerics]\ndamping_ratio = -0.1\n"),
                "s.toml:10: [numerics] `damping_ratio` = -0.1 is out of range",
            ),
            (
                &(OK.to_string() + "[numerics]\nskin = 0\n"),
                "s.toml:10: [numerics] `skin` must be a finite number greater than 0",
            ),
            (&(OK.to_string() + "[numerics]\nfoo = 1\n"), "s.toml:10: unknown field `foo`"),
            (&(OK.to_string() + "[numerics]\nprecision = \"f16\"\n"), "s.toml:10: `precision`: unknown variant `f16`"),
            (
                &OK.replace("radius_max = 0.75", "radius_max = 10.5"),
                "s.toml:5: [particles] `radius_max` gives a size ratio R_max/R_min = 21",
            ),
            ("[particles\n", "s.toml:1:"),
            (&(OK.to_string() + "[numerics]\nmath = \"micromath\"\n"), "needs precision = \"f32\""),
            (
                &(OK.to_string() + "[numerics]\nlocal_damping = 1.0\n"),
                "s.toml:10: [numerics] `local_damping` = 1: allowed 0 <= local_damping < 1",
            ),
            (
                &OK.replace("stress = 1e-4", "stress = 1e-4\nlocal_damping = -0.2"),
                "s.toml:9: [[stage]] #1 `local_damping` = -0.2: allowed 0 <= local_damping < 1",
            ),
            (
                &OK.replace("stress = 1e-4", "stress = 1e-4\nrestitution = 0"),
                "s.toml:9: [[stage]] #1 `restitution` = 0: allowed 0 < restitution <= 1",
            ),
            (
                &OK.replace("stress = 1e-4", "stress = 1e-4\nrestitution = 1.2"),
                "s.toml:9: [[stage]] #1 `restitution` = 1.2: allowed 0 < restitution <= 1",
            ),
            (&(OK.to_string() + &shear.replace("1e-5", "0.0")), "`strain_rate` = 0: a strain-controlled stage needs"),
            (&(OK.to_string() + &shear.replace("= 0.1", "= -0.1")), "`until_axial_strain` = -0.1: must have the sign"),
            (&(OK.to_string() + shear + "ufr_below = 0.01\n"), "unknown field `ufr_below`"),
            (
                &(OK.to_string() + &shear.replace("triaxial", "constant_volume") + "servo_max_rate = 1e-3\n"),
                "unknown field `servo_max_rate`",
            ),
            (&OK.replace("stress = 1e-4", "stress = 1e-4\nservo_max_rate = 1e-3"), "unknown field `servo_max_rate`"),
            (
                &OK.replace("[[stage]]\nkind = \"isotropic\"\nstress = 1e-4\n", shear),
                "s.toml: [[stage]] #1 `lateral_stress` is required",
            ),
            (
                &OK.replace("seed", "x").replace("count = 10", "count = 10\npacking = \"p.csv\""),
                "[particles] `count` cannot be combined with `packing`",
            ),
            (
                &OK.replace("count = 10\nradius_min = 0.5\nradius_max = 0.75", "packing = \"p.csv\"\nseed = 3"),
                "[particles] `seed` cannot be combined",
            ),
            (
                &OK.replace("count = 10", "count = 10\ncell = [10.0, 10.0, 10.0]"),
                "[particles] `cell` has a meaning only with",
            ),
            (
                &OK.replace("radius_max = 0.75", "radius_max = 0.75\nradii = [0.5]"),
                "[particles] `radii` has no meaning with distribution = \"uniform\"",
            ),
        ];
        for (text, want) in table {
            let e = parse(text).expect_err(text).to_string();
            assert!(e.contains(want), "{e:?} does not contain {want:?}");
            assert!(!e.contains('\n'), "one line: {e:?}");
        }
    }

    #[test]
    fn si_scene_keeps_its_units_until_resolved() {
        let t = "units = \"si\"\n[material]\ndensity = 2500.0\nyoungs_modulus = 70e9\n[particles]\ncount = 10\nradius_min = 0.5e-3\nradius_max = 0.75e-3\n[[stage]]\nkind = \"isotropic\"\nstress = 7e6\nstrain_rate = 5291.0\n";
        let s = parse(t).unwrap();
        assert_eq!(s.si, Some((2500.0, 70e9)));
        let ParticleSource::Generate { distribution: Distribution::Uniform { min, max }, .. } = s.particles else {
            panic!()
        };
        assert_eq!((min, max), (0.5e-3, 0.75e-3));
        let sc = s.scales(min).unwrap().unwrap();
        assert!((sc.l0().0 - 1e-3).abs() < 1e-18);
    }

    #[test]
    fn a_derived_scene_reads_back_as_written_and_names_its_origin() {
        let s = Scene::default_scene();
        let d = s.derive("unchanged", |_| {}).unwrap();
        assert_eq!(d.keys, s.keys);
        assert_eq!(d.source, "built-in default scene (unchanged)");
        let fast = s.derive("rates x 4", |k| k.stages.iter_mut().for_each(|st| st.map_rates(|r| 4.0 * r))).unwrap();
        let StageSpec::Triaxial { strain_rate, .. } = fast.keys.stages[1] else { panic!() };
        assert_eq!(strain_rate, 4.0 * 2e-5);
        // a derived value the checks refuse is reported in the derived scene, not the file
        let e = s.derive("zero stress", |k| k.stages[0].map_stresses(|_| 0.0)).unwrap_err().to_string();
        assert!(e.starts_with("built-in default scene (zero stress):"), "{e}");
    }
}
