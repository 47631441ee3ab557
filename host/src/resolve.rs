//! The one resolution of a scene: [`Door`] fixes the units once the particles' smallest
//! radius is known (L0 = 2·R_min for SI scenes), [`resolve`] turns the scene as written into
//! every dimensionless value a run needs ([`Resolved`]): the kernel's [`Params`], Δt̃, each
//! stage's loading and end conditions, the output settings. A fresh run and a resumed one
//! both call it, with the same inputs (a checkpoint stores R_min as the file gave it);
//! nothing downstream converts a unit, finds R_min or computes Δt̃ again.

use dimdem_core::{AxisControl, CellControl, Number, Params, Scales, MAX_STRAIN_PER_STEP};
use serde::Serialize;

use crate::error::InputError;
use crate::scene::{
    parse_plane, Key, Math, Precision, Scene, StageKind, StageSpec, DEFAULT_ISOTROPIC_RATE, DEFAULT_MAX_STEPS,
};

/// The units of a scene, fixed: its SI scales (L0 = 2·R_min of its particles) or none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Door {
    /// ρ, E, L0 of an SI scene
    pub scales: Option<Scales>,
    /// the smallest radius of the particles in the file's units (what L0 was taken from)
    pub source_r_min: f64,
}

impl Door {
    /// The units of `scene` whose particles' smallest radius is `source_r_min` (file units).
    pub fn new(scene: &Scene, source_r_min: f64) -> Result<Self, InputError> {
        Ok(Self { scales: scene.scales(source_r_min)?, source_r_min })
    }
    /// File lengths to L0: the factor 1/L0 (1 for a dimensionless scene).
    pub fn length_factor(&self) -> f64 {
        match self.scales {
            None => 1.0,
            Some(s) => 1.0 / s.l0().0,
        }
    }
    /// A file velocity in L0/T0.
    pub fn velocity(&self, v: f64) -> f64 {
        match self.scales {
            None => v,
            Some(s) => v / s.velocity_unit().0,
        }
    }
    fn stress_factor(&self) -> f64 {
        self.scales.map_or(1.0, |s| 1.0 / s.youngs_modulus().0)
    }
    fn rate_factor(&self) -> f64 {
        self.scales.map_or(1.0, |s| s.t0().0)
    }
    /// A dimensionless rate in the file's units, with the unit's name.
    pub fn rate_in_file_units(&self, r: f64) -> (f64, &'static str) {
        match self.scales {
            None => (r, "per T0"),
            Some(s) => (r / s.t0().0, "1/s"),
        }
    }
}

/// Cyclic loading of a strain-controlled stage (dimensionless; fields in alphabetical order).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cyclic {
    /// amplitude of the controlled strain (ε_a, or γ) or, with `by_stress`, of q (or τ)
    pub amplitude: f64,
    /// the amplitude is a stress
    pub by_stress: bool,
    /// full cycles
    pub cycles: u32,
}

/// One stage as the run drives it, dimensionless (fields in alphabetical order, the key order
/// of `summary.json`'s `inputs.dimensionless.stages`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stage {
    /// b of a true triaxial stage
    pub b: f64,
    /// a simple shear holds its normal length (undrained)
    pub constant_volume: bool,
    /// cyclic loading
    pub cyclic: Option<Cyclic>,
    /// ξ of the stage: its own `damping_ratio`, or `[numerics]`'s
    pub damping_ratio: f64,
    /// the duration of a deformation stage (T0)
    pub duration: f64,
    /// the stresses a deformation stage holds, (i, j, σ̃) with i ≤ j
    pub held: [Option<f64>; 6],
    /// kind
    pub kind: StageKind,
    /// triaxial lateral σ̃, the mean stress of constant_p and true_triaxial, the normal stress
    /// of a drained simple shear
    pub lateral_stress: f64,
    /// Cundall's local damping α_l of the stage: its own `local_damping`, or `[numerics]`'s
    pub local_damping: f64,
    /// the restitution e of the stage's contact dashpots: its own `restitution`, or
    /// `[material]`'s (1: none)
    pub restitution: f64,
    /// step budget
    pub max_steps: u64,
    /// the plane (i, j) of a simple shear, v_i = γ̇·x_j
    pub plane: Option<(usize, usize)>,
    /// the strain over which the stage's rate rises from 0 (0: none; [`crate::drive::ramp`])
    pub ramp_strain: f64,
    /// the servo's largest rate (axial stages with a servo, simple shear, deformation), the
    /// default lowered to the kernel's limit
    pub servo_max_rate: f64,
    /// ε̇̃ (axial for axial stages, γ̇̃ for simple shear, the servo's largest rate for
    /// isotropic ones)
    pub strain_rate: f64,
    /// isotropic target σ̃
    pub stress: f64,
    /// UFR to reach (isotropic, relax)
    pub ufr_below: Option<f64>,
    /// target ε_a (axial stages) or γ (simple shear); 0 for a cyclic stage
    pub until_axial_strain: f64,
    /// the velocity gradient of a deformation stage (1/T0)
    pub velocity_gradient: [[f64; 3]; 3],
}

/// The components of [`Stage::held`]: xx, yy, zz, yz, xz, xy.
pub const HELD_COMPONENTS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

impl Stage {
    /// How the stage drives the cell (the kernel's [`CellControl`]), its controlled rate
    /// multiplied by `direction` (±1: a cyclic stage's current half cycle).
    pub fn control_in(&self, direction: f64) -> CellControl {
        let r = self.strain_rate * direction;
        let stress = |target| AxisControl::Stress { target, max_rate: self.servo_max_rate };
        match self.kind {
            StageKind::Isotropic => CellControl::isotropic(self.stress, self.strain_rate),
            StageKind::Triaxial => CellControl::triaxial(r, self.lateral_stress, self.servo_max_rate),
            StageKind::ConstantVolume => CellControl::constant_volume(r),
            StageKind::Oedometric => CellControl::oedometric(r),
            StageKind::ConstantP => CellControl::stress_path(r, self.lateral_stress, 0.0, self.servo_max_rate),
            StageKind::TrueTriaxial => CellControl::stress_path(r, self.lateral_stress, self.b, self.servo_max_rate),
            StageKind::SimpleShear => {
                let (i, j) = self.plane.unwrap_or((0, 1));
                let normal = if self.constant_volume { AxisControl::Rate(0.0) } else { stress(self.lateral_stress) };
                CellControl::simple_shear(i, j, r, normal)
            }
            StageKind::Deformation => {
                let held: Vec<(usize, usize, f64)> =
                    HELD_COMPONENTS.iter().zip(self.held).filter_map(|(&(i, j), v)| v.map(|v| (i, j, v))).collect();
                CellControl::from_velocity_gradient(&self.velocity_gradient, &held, self.servo_max_rate)
            }
            StageKind::Relax => CellControl::fixed(),
        }
    }
    /// A stage of `kind` with a budget of `max_steps` and every value zero or absent, for
    /// [`resolve`] to fill in from the scene.
    pub fn empty(kind: StageKind, max_steps: u64) -> Self {
        Self {
            kind,
            stress: 0.0,
            lateral_stress: 0.0,
            strain_rate: 0.0,
            servo_max_rate: 0.0,
            until_axial_strain: 0.0,
            plane: None,
            ramp_strain: 0.0,
            constant_volume: false,
            b: 0.0,
            velocity_gradient: [[0.0; 3]; 3],
            held: [None; 6],
            duration: 0.0,
            cyclic: None,
            damping_ratio: 0.0,
            local_damping: 0.0,
            restitution: 1.0,
            max_steps,
            ufr_below: None,
        }
    }
    /// How the stage drives the cell at its start.
    pub fn control(&self) -> CellControl {
        self.control_in(1.0)
    }

    /// The stresses the stage drives the cell to or holds (σ̃), each named by its scene key:
    /// `stress` (isotropic), `lateral_stress` (triaxial), `mean_stress` (constant_p,
    /// true_triaxial), `normal_stress` (a drained simple shear), `stress.xx` … `stress.xy` (the
    /// components a deformation holds); none for the strain-driven kinds and relax.
    pub fn controlled_stresses(&self) -> Vec<(&'static str, f64)> {
        const HELD: [&str; 6] = ["stress.xx", "stress.yy", "stress.zz", "stress.yz", "stress.xz", "stress.xy"];
        match self.kind {
            StageKind::Isotropic => vec![("stress", self.stress)],
            StageKind::Triaxial => vec![("lateral_stress", self.lateral_stress)],
            StageKind::ConstantP | StageKind::TrueTriaxial => vec![("mean_stress", self.lateral_stress)],
            StageKind::SimpleShear if !self.constant_volume => vec![("normal_stress", self.lateral_stress)],
            StageKind::Deformation => HELD.iter().zip(self.held).filter_map(|(k, v)| Some((*k, v?))).collect(),
            _ => Vec::new(),
        }
    }

    /// The rate the stage is driven at (1/T0), named by its scene key: `strain_rate` (axial
    /// kinds; for isotropic the servo's largest rate), `shear_rate` (simple shear), the largest
    /// |L̃_ij| of a deformation's `velocity_gradient`; none for relax.
    pub fn controlled_rate(&self) -> Option<(&'static str, f64)> {
        match self.kind {
            StageKind::SimpleShear => Some(("shear_rate", self.strain_rate)),
            StageKind::Deformation => Some(("velocity_gradient", self.strain_rate)),
            StageKind::Relax => None,
            _ => Some(("strain_rate", self.strain_rate)),
        }
    }

    /// The strain the stage ends at, named by its scene key: `until_axial_strain` (axial
    /// kinds), `until_shear_strain` (simple shear, γ); none for the other kinds and for a
    /// cyclic stage (it ends after its cycles).
    pub fn target_strain(&self) -> Option<(&'static str, f64)> {
        if self.cyclic.is_some() {
            return None;
        }
        match self.kind {
            StageKind::SimpleShear => Some(("until_shear_strain", self.until_axial_strain)),
            k if k.is_shear() => Some(("until_axial_strain", self.until_axial_strain)),
            _ => None,
        }
    }
}

/// The servo's largest rate when none is written, for a loading whose largest rate is `rate`
/// (1/T0) at Δt̃ `dt`: ten times `rate`, at least 1e-3 per T0, at most the kernel's limit of
/// [`MAX_STRAIN_PER_STEP`] per step.
pub fn default_servo_max_rate(rate: f64, dt: f64) -> f64 {
    (10.0 * rate.abs()).max(1e-3).min(MAX_STRAIN_PER_STEP / dt)
}

/// Everything a run of a scene needs, dimensionless.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// the scene's name (for messages)
    pub source: String,
    /// the units
    pub door: Door,
    /// the kernel's parameters (Δt as a fraction of the paper's Δt_c, ξ: the world resolves
    /// both from its particles to the same values as below)
    pub params: Params,
    /// Δt/Δt_c as given
    pub dt_over_dt_c: f64,
    /// R̃_min of the particles
    pub r_min: f64,
    /// Δt̃, `params.time_step` at `r_min` (an adaptive step's first)
    pub dt: f64,
    /// precision of the kernel
    pub precision: Precision,
    /// square-root backend
    pub math: Math,
    /// steps between history rows
    pub output_every: u64,
    /// the stages, in order
    pub stages: Vec<Stage>,
    /// what the scene asks for that is legitimate but probably not meant ([`warnings`])
    pub warnings: Vec<String>,
}

/// Resolves `scene` with units `door` for particles whose smallest radius is `r_min` (L0):
/// stresses and rates made dimensionless, defaults applied, Δt̃ = Δt/Δt_c·2·R̃_min, and every
/// stage's rates checked against the kernel's limit of [`MAX_STRAIN_PER_STEP`] per step: a
/// rate written in the scene beyond it is refused at its line, in the file's units; the
/// triaxial servo's default largest rate is lowered to the limit instead.
pub fn resolve(scene: &Scene, door: Door, r_min: f64) -> Result<Resolved, InputError> {
    let params = scene.params();
    let dt = params.time_step.resolve(r_min);
    // an adaptive step shortens itself to what the loading allows: only a fixed one can be
    // refused for a rate
    let limit = if params.time_step.is_adaptive() { f64::INFINITY } else { MAX_STRAIN_PER_STEP / dt };
    let rs = Resolver {
        scene,
        door,
        dt,
        limit,
        restitution: params.material.restitution,
        stress_f: door.stress_factor(),
        rate_f: door.rate_factor(),
    };
    let mut stages = Vec::with_capacity(scene.keys.stages.len());
    let mut last_stress = None;
    for (i, spec) in scene.keys.stages.iter().enumerate() {
        let st = rs.stage(i, spec, last_stress)?;
        if st.kind == StageKind::Isotropic {
            last_stress = Some(st.stress);
        }
        stages.push(st);
    }
    let n = &scene.numerics;
    let mut r = Resolved {
        source: scene.source.clone(),
        door,
        params,
        dt_over_dt_c: n.dt_over_dt_c,
        r_min,
        dt,
        precision: n.precision,
        math: n.math,
        output_every: n.output_every,
        stages,
        warnings: Vec::new(),
    };
    r.warnings = warnings(scene, &r);
    Ok(r)
}

/// What [`resolve`] turns each stage with: the scene, its units, Δt̃ and the largest rate a
/// fixed step takes (∞ for an adaptive one).
struct Resolver<'s> {
    scene: &'s Scene,
    door: Door,
    dt: f64,
    limit: f64,
    /// `[material]`'s e, of every stage that gives none
    restitution: f64,
    stress_f: f64,
    rate_f: f64,
}

impl Resolver<'_> {
    /// The refusal of stage `i`'s rate `r` (1/T0) at `key`, in the file's units.
    fn refuse(&self, i: usize, key: &'static str, r: f64) -> InputError {
        let (shown, unit) = self.door.rate_in_file_units(r);
        let (allowed, _) = self.door.rate_in_file_units(MAX_STRAIN_PER_STEP / self.dt);
        self.scene.error(
            Key::stage(i, key),
            format!(
                "= {} {unit}: moves the cell by {} per step at dt = {} T0; the kernel takes at most {MAX_STRAIN_PER_STEP} per step (|rate| <= {} {unit})",
                Number(shown),
                Number(r.abs() * self.dt),
                Number(self.dt),
                Number(allowed)
            ),
        )
    }

    /// A written rate of stage `i` made dimensionless, refused beyond the limit.
    fn rate(&self, i: usize, key: &'static str, r: f64) -> Result<f64, InputError> {
        let r = r * self.rate_f;
        if r.abs() > self.limit {
            Err(self.refuse(i, key, r))
        } else {
            Ok(r)
        }
    }

    /// The servo's largest rate of stage `i` loaded at `rate`: as written (refused beyond the
    /// limit), or by default ten times the stage's, at least 1e-3 per T0, lowered to the limit.
    fn servo(&self, i: usize, written: Option<f64>, rate: f64) -> Result<f64, InputError> {
        match written {
            Some(r) if r * self.rate_f > self.limit => Err(self.refuse(i, "servo_max_rate", r * self.rate_f)),
            Some(r) => Ok(r * self.rate_f),
            None => Ok(default_servo_max_rate(rate, self.dt)),
        }
    }

    /// A written stress, or the last isotropic stage's (the scene's checks guarantee one
    /// when it is absent).
    fn stress(&self, written: Option<f64>, last: Option<f64>) -> f64 {
        written.map_or(last.unwrap_or(0.0), |x| x * self.stress_f)
    }

    /// Stage `i` as written, resolved; `last_stress` is the last isotropic stage's σ̃.
    fn stage(&self, i: usize, spec: &StageSpec, last_stress: Option<f64>) -> Result<Stage, InputError> {
        let numerics = &self.scene.numerics;
        let mut st = Stage::empty(spec.kind(), spec.max_steps().map_or(DEFAULT_MAX_STEPS, |k| k.max(1) as u64));
        st.damping_ratio = spec.damping_ratio().unwrap_or(numerics.damping_ratio);
        st.local_damping = spec.local_damping().unwrap_or(numerics.local_damping);
        st.restitution = spec.restitution().unwrap_or(self.restitution);
        st.ramp_strain = spec.ramp_strain().unwrap_or(0.0);
        if let Some((Some(n), amp, samp)) = spec.cyclic() {
            st.cyclic = Some(match (amp, samp) {
                (_, Some(a)) => Cyclic { cycles: n as u32, amplitude: a * self.stress_f, by_stress: true },
                (a, None) => Cyclic { cycles: n as u32, amplitude: a.unwrap_or(0.0), by_stress: false },
            });
        }
        match spec {
            StageSpec::Isotropic { stress, strain_rate, ufr_below, .. } => {
                st.stress = stress * self.stress_f;
                st.strain_rate = strain_rate.map_or(DEFAULT_ISOTROPIC_RATE, |r| r * self.rate_f);
                st.ufr_below = Some(ufr_below.unwrap_or(0.01));
                if st.strain_rate.abs() > self.limit {
                    return Err(self.refuse(i, "strain_rate", st.strain_rate));
                }
            }
            StageSpec::Triaxial { lateral_stress, strain_rate, until_axial_strain, servo_max_rate, .. } => {
                st.strain_rate = self.rate(i, "strain_rate", *strain_rate)?;
                st.until_axial_strain = until_axial_strain.unwrap_or(0.0);
                st.lateral_stress = self.stress(*lateral_stress, last_stress);
                st.servo_max_rate = self.servo(i, *servo_max_rate, st.strain_rate)?;
            }
            StageSpec::ConstantP { mean_stress, strain_rate, until_axial_strain, servo_max_rate, .. } => {
                st.strain_rate = self.rate(i, "strain_rate", *strain_rate)?;
                st.until_axial_strain = until_axial_strain.unwrap_or(0.0);
                st.lateral_stress = self.stress(*mean_stress, last_stress);
                st.servo_max_rate = self.servo(i, *servo_max_rate, st.strain_rate)?;
            }
            StageSpec::TrueTriaxial { mean_stress, strain_rate, until_axial_strain, b, servo_max_rate, .. } => {
                st.strain_rate = self.rate(i, "strain_rate", *strain_rate)?;
                st.b = *b;
                st.until_axial_strain = *until_axial_strain;
                st.lateral_stress = self.stress(*mean_stress, last_stress);
                st.servo_max_rate = self.servo(i, *servo_max_rate, st.strain_rate)?;
            }
            StageSpec::ConstantVolume { strain_rate, until_axial_strain, .. }
            | StageSpec::Oedometric { strain_rate, until_axial_strain, .. } => {
                // constant volume moves the lateral sides at half the axial rate: the axial
                // rate is the largest
                st.strain_rate = self.rate(i, "strain_rate", *strain_rate)?;
                st.until_axial_strain = until_axial_strain.unwrap_or(0.0);
            }
            StageSpec::SimpleShear { .. } => self.simple_shear(i, spec, last_stress, &mut st)?,
            StageSpec::Deformation { .. } => self.deformation(i, spec, &mut st)?,
            StageSpec::Relax { ufr_below, .. } => st.ufr_below = *ufr_below,
        }
        Ok(st)
    }

    /// A simple shear: the tensor rate is half the engineering one, the spin the other half,
    /// so the limit is on γ̇/2 per step.
    fn simple_shear(&self, i: usize, spec: &StageSpec, last: Option<f64>, st: &mut Stage) -> Result<(), InputError> {
        let StageSpec::SimpleShear {
            shear_rate,
            plane,
            normal_stress,
            constant_volume,
            until_shear_strain,
            servo_max_rate,
            ..
        } = spec
        else {
            return Ok(());
        };
        st.strain_rate = shear_rate * self.rate_f;
        if (0.5 * st.strain_rate).abs() > self.limit {
            return Err(self.refuse(i, "shear_rate", st.strain_rate));
        }
        st.plane = Some(plane.as_deref().and_then(parse_plane).unwrap_or((0, 1)));
        st.constant_volume = *constant_volume == Some(true);
        st.lateral_stress = self.stress(*normal_stress, last);
        st.until_axial_strain = until_shear_strain.unwrap_or(0.0);
        st.servo_max_rate = self.servo(i, *servo_max_rate, st.strain_rate)?;
        Ok(())
    }

    /// A deformation: its velocity gradient (each entry within the limit), the largest |L̃_ij|
    /// as its rate, its duration and the stresses it holds.
    fn deformation(&self, i: usize, spec: &StageSpec, st: &mut Stage) -> Result<(), InputError> {
        let StageSpec::Deformation { velocity_gradient, stress, duration, servo_max_rate, .. } = spec else {
            return Ok(());
        };
        let mut largest = 0.0f64;
        for (r, row) in velocity_gradient.iter().enumerate() {
            for (c, x) in row.iter().enumerate() {
                st.velocity_gradient[r][c] = self.rate(i, "velocity_gradient", *x)?;
                largest = largest.max(st.velocity_gradient[r][c].abs());
            }
        }
        st.strain_rate = largest;
        st.duration = duration / self.rate_f;
        for (ci, cj, v, _) in stress.map(|s| s.components()).unwrap_or_default() {
            let k = HELD_COMPONENTS.iter().position(|&p| p == (ci, cj)).unwrap_or(0);
            st.held[k] = Some(v * self.stress_f);
        }
        st.servo_max_rate = self.servo(i, *servo_max_rate, largest)?;
        Ok(())
    }
}

/// The largest inertial number of a quasi-static shear stage (docs/PHYSICS.md §6).
pub const QUASI_STATIC_INERTIAL_NUMBER: f64 = 1e-2;

/// The largest σ̃ at which Hertz contacts hold (overlaps of a few per cent).
pub const HERTZ_STRESS: f64 = 1e-2;

/// What a scene asks for that a run can do but that is probably not meant, found before it
/// runs for hundreds of thousands of steps: a shear stage outside the quasi-static range
/// (inertial number I = |ε̇̃|·d̃/√σ̃ above [`QUASI_STATIC_INERTIAL_NUMBER`], d̃ = 2·R̃_min, σ̃
/// the confining stress), ξ > 1 (overdamped), Δt/Δt_c < 1e-3, an SI stress below 1 Pa or an
/// SI rate below 1e-6 1/s (probably written in dimensionless units), σ̃ > [`HERTZ_STRESS`],
/// local damping beside a mass damping left to its default.
pub fn warnings(scene: &Scene, r: &Resolved) -> Vec<String> {
    let mut w = Vec::new();
    let n = &scene.numerics;
    let xi = r.stages.iter().map(|st| st.damping_ratio).fold(n.damping_ratio, f64::max);
    if xi > 1.0 {
        w.push(format!(
            "damping_ratio = {}: above 1 the damping is supercritical at the highest frequency, and slows every mode below it",
            Number(xi)
        ));
    }
    // local damping or dashpots beside a mass damping nobody asked for (Yade's, PFC's and
    // LIGGGHTS's runs have none)
    let local =
        |st: &Stage| (st.local_damping > 0.0).then(|| format!("local_damping = {} acts", Number(st.local_damping)));
    let alone = "local damping alone, as in Yade's NewtonIntegrator(damping = ...) and PFC";
    w.extend(beside_default_mass(scene, r, local, alone));
    let dashpots = |st: &Stage| {
        (st.restitution < 1.0).then(|| format!("restitution = {}: the contact dashpots act", Number(st.restitution)))
    };
    let alone = "the dashpots alone, as in LIGGGHTS's model hertz and Yade's MindlinPhys(en = ...)";
    w.extend(beside_default_mass(scene, r, dashpots, alone));
    if !n.time_step.is_adaptive() && n.dt_over_dt_c < 1e-3 {
        w.push(format!(
            "dt_over_dt_c = {}: below 1e-3 a run takes a thousand times the steps it needs for stability",
            Number(n.dt_over_dt_c)
        ));
    }
    if let crate::scene::ParticleSource::Generate { count, distribution, .. } = &scene.particles {
        if let Some(msg) = distribution.coarse_end_warning(*count) {
            w.push(format!("[particles] {msg}"));
        }
    }
    let mut confining = None;
    for (i, (st, spec)) in r.stages.iter().zip(&scene.keys.stages).enumerate() {
        let name = format!("stage {} ({})", i + 1, st.kind.name());
        w.extend(stage_warnings(&name, st, r.r_min, &mut confining));
        if r.door.scales.is_some() {
            w.extend(si_warnings(&name, spec));
        }
    }
    w
}

/// The first stage where a damping (`acts`: what it says of a stage whose model acts)
/// runs beside the default mass damping, which the scene did not ask for: write
/// damping_ratio = 0 for `alone`.
fn beside_default_mass(
    scene: &Scene,
    r: &Resolved,
    acts: impl Fn(&Stage) -> Option<String>,
    alone: &str,
) -> Option<String> {
    let defaulted = scene.keys.numerics.damping_ratio.is_none();
    r.stages.iter().zip(&scene.keys.stages).enumerate().find_map(|(i, (st, spec))| {
        let said = acts(st).filter(|_| st.damping_ratio > 0.0 && defaulted && spec.damping_ratio().is_none())?;
        Some(format!(
            "stage {} ({}): {said} beside the default mass damping (damping_ratio = {}); write damping_ratio = 0 for {alone}",
            i + 1,
            st.kind.name(),
            Number(st.damping_ratio)
        ))
    })
}

/// A stage's stress beyond Hertz contacts and its shear beyond the quasi-static range (at the
/// last stress a stage confined the sample with, `confining`, which this stage may set).
fn stage_warnings(name: &str, st: &Stage, r_min: f64, confining: &mut Option<f64>) -> Vec<String> {
    let mut w = Vec::new();
    let stress = match st.kind {
        StageKind::Isotropic => Some(st.stress),
        StageKind::Triaxial | StageKind::ConstantP | StageKind::TrueTriaxial => Some(st.lateral_stress),
        StageKind::SimpleShear if !st.constant_volume => Some(st.lateral_stress),
        _ => None,
    };
    if let Some(s) = stress {
        *confining = Some(s);
        if s > HERTZ_STRESS {
            w.push(format!(
                "{name}: stress {} E is above {HERTZ_STRESS} E: overlaps of several per cent, beyond where Hertz contacts hold",
                Number(s)
            ));
        }
    }
    if st.kind.is_sheared() {
        if let Some(p) = confining.filter(|p| *p > 0.0) {
            let i_n = dimdem_core::inertial_number(st.strain_rate, 2.0 * r_min, p);
            if i_n > QUASI_STATIC_INERTIAL_NUMBER {
                let key = if st.kind == StageKind::SimpleShear { "shear_rate" } else { "strain_rate" };
                w.push(format!(
                    "{name}: inertial number I = {} is above {QUASI_STATIC_INERTIAL_NUMBER}: the shear is not quasi-static (lower {key})",
                    Number(i_n)
                ));
            }
        }
    }
    w
}

/// An SI stage's stress below 1 Pa or rate below 1e-6 1/s: probably written in dimensionless
/// units.
fn si_warnings(name: &str, spec: &StageSpec) -> Vec<String> {
    let small = |what: &str, v: f64, unit: &str, below: f64| {
        (v != 0.0 && v.abs() < below).then(|| {
            format!(
                "{name}: {what} = {} {unit} is below {} {unit}: was it written in dimensionless units?",
                Number(v),
                Number(below)
            )
        })
    };
    let (stress, rate) = match spec {
        StageSpec::Isotropic { stress, strain_rate, .. } => (Some(*stress), *strain_rate),
        StageSpec::Triaxial { lateral_stress, strain_rate, .. } => (*lateral_stress, Some(*strain_rate)),
        StageSpec::ConstantP { mean_stress, strain_rate, .. }
        | StageSpec::TrueTriaxial { mean_stress, strain_rate, .. } => (*mean_stress, Some(*strain_rate)),
        StageSpec::ConstantVolume { strain_rate, .. } | StageSpec::Oedometric { strain_rate, .. } => {
            (None, Some(*strain_rate))
        }
        StageSpec::SimpleShear { normal_stress, shear_rate, .. } => (*normal_stress, Some(*shear_rate)),
        StageSpec::Deformation { .. } | StageSpec::Relax { .. } => (None, None),
    };
    stress
        .and_then(|s| small("stress", s, "Pa", 1.0))
        .into_iter()
        .chain(rate.and_then(|x| small("strain_rate", x, "1/s", 1e-6)))
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use std::path::PathBuf;

    use super::*;

    /// A stage of `kind` with every value zero (tests fill in what they need).
    pub(crate) fn stage(kind: StageKind) -> Stage {
        Stage { servo_max_rate: 1e-3, ..Stage::empty(kind, 1) }
    }

    const OK: &str = "units = \"dimensionless\"\n[particles]\ncount = 10\nradius_min = 0.5\nradius_max = 0.75\n[[stage]]\nkind = \"isotropic\"\nstress = 1e-4\n";

    fn resolved(text: &str, r_min: f64) -> Result<Resolved, InputError> {
        let sc = Scene::parse(text, "s.toml", PathBuf::new()).expect(text);
        resolve(&sc, Door::new(&sc, 0.5)?, r_min)
    }

    #[test]
    fn rates_beyond_the_kernel_limit_are_refused_where_written_and_defaults_lowered() {
        // dt_over_dt_c = 0.5 at R̃_min = 0.5: dt = 0.5 T0, and the kernel takes |rate|·dt <= 0.01,
        // so |rate| <= 0.02 per T0
        let base = OK.to_string() + "[numerics]\ndt_over_dt_c = 0.5\n";
        let shear = "[[stage]]\nkind = \"triaxial\"\nstrain_rate = RATE\nuntil_axial_strain = 0.1\n";
        // (scene text, Ok(servo rate of the last stage) or Err(message fragment))
        let table: Vec<(String, Result<f64, &str>)> = vec![
            (base.clone(), Ok(1e-3)),
            (
                base.replace("stress = 1e-4", "stress = 1e-4\nstrain_rate = 0.03"),
                Err("s.toml:9: [[stage]] #1 `strain_rate` = 0.03 per T0: moves the cell by 0.015 per step"),
            ),
            (base.clone() + &shear.replace("RATE", "0.019"), Ok(0.02)),
            (
                base.clone() + &shear.replace("RATE", "-0.021").replace("= 0.1", "= -0.1"),
                Err("#2 `strain_rate` = -0.021 per T0"),
            ),
            (
                base.clone() + &shear.replace("RATE", "1e-3") + "servo_max_rate = 0.05\n",
                Err("#2 `servo_max_rate` = 0.05 per T0"),
            ),
            (base.clone() + &shear.replace("RATE", "1e-3") + "servo_max_rate = 0.02\n", Ok(0.02)),
            (base.clone() + &shear.replace("RATE", "1e-5"), Ok(1e-3)),
        ];
        for (text, want) in table {
            match (resolved(&text, 0.5), want) {
                (Ok(r), Ok(servo)) => {
                    let last = r.stages.last().unwrap();
                    let got = if last.kind == StageKind::Isotropic { last.strain_rate } else { last.servo_max_rate };
                    assert_eq!(got, servo, "{text}");
                    assert_eq!(r.dt, 0.5);
                }
                (Err(e), Err(frag)) => {
                    let e = e.to_string();
                    assert!(e.contains(frag), "{e:?} does not contain {frag:?}");
                    assert!(e.contains("at most 0.01 per step (|rate| <= 0.02 per T0)"), "{e:?}");
                }
                (r, w) => panic!("{text}: {r:?}, expected {w:?}"),
            }
        }
    }

    #[test]
    fn a_stage_takes_its_own_restitution_or_the_materials() {
        let text = OK.replace("[particles]", "[material]\nrestitution = 0.5\n[particles]")
            + "[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-5\nuntil_axial_strain = 0.01\nrestitution = 1\n"
            + "[[stage]]\nkind = \"relax\"\nmax_steps = 100\nrestitution = 0.2\n";
        let sc = Scene::parse(&text, "s.toml", PathBuf::new()).expect(&text);
        let r = resolve(&sc, Door::new(&sc, 0.5).unwrap(), 0.5).unwrap();
        let e: Vec<f64> = r.stages.iter().map(|st| st.restitution).collect();
        assert_eq!(e, [0.5, 1.0, 0.2]);
        assert_eq!(r.params.material.restitution, 0.5, "the world starts with the material's");
    }

    #[test]
    fn warnings_name_what_is_probably_not_meant() {
        let shear = "[[stage]]\nkind = \"triaxial\"\nstrain_rate = RATE\nuntil_axial_strain = 0.1\n";
        let si = "units = \"si\"\n[material]\ndensity = 2500.0\nyoungs_modulus = 70e9\n[particles]\ncount = 10\nradius_min = 0.5e-3\n[[stage]]\nkind = \"isotropic\"\nstress = STRESS\nstrain_rate = 5291.0\n[[stage]]\nkind = \"triaxial\"\nstrain_rate = 1e-7\nuntil_axial_strain = 0.1\n";
        // (scene, r_min of its particles in the file's units, fragments expected, in order)
        let table: Vec<(String, f64, Vec<&str>)> = vec![
            (OK.to_string() + &shear.replace("RATE", "1e-5"), 0.5, vec![]),
            // I = 1e-3·1/√1e-4 = 0.1
            (OK.to_string() + &shear.replace("RATE", "1e-3"), 0.5, vec!["stage 2 (triaxial): inertial number I = 0.1"]),
            (OK.to_string() + "[numerics]\ndamping_ratio = 1.5\n", 0.5, vec!["damping_ratio = 1.5"]),
            (OK.to_string() + "[numerics]\ndt_over_dt_c = 1e-4\n", 0.5, vec!["dt_over_dt_c = 0.0001"]),
            // local damping beside the default mass damping; not when ξ is written (0 or not)
            (
                OK.to_string() + "[numerics]\nlocal_damping = 0.2\n",
                0.5,
                vec!["stage 1 (isotropic): local_damping = 0.2 acts beside the default mass damping"],
            ),
            (OK.to_string() + "[numerics]\nlocal_damping = 0.2\ndamping_ratio = 0.0\n", 0.5, vec![]),
            (OK.to_string() + "[numerics]\nlocal_damping = 0.2\ndamping_ratio = 0.05\n", 0.5, vec![]),
            // dashpots beside the default mass damping; not when ξ is written
            (
                OK.replace("[particles]", "[material]\nrestitution = 0.5\n[particles]"),
                0.5,
                vec![
                    "stage 1 (isotropic): restitution = 0.5: the contact dashpots act beside the default mass damping",
                ],
            ),
            // a stage's own dashpots, named by the stage; none when that stage is undamped
            (
                OK.replace("stress = 1e-4", "stress = 1e-4\nrestitution = 0.3"),
                0.5,
                vec!["stage 1 (isotropic): restitution = 0.3: the contact dashpots act beside"],
            ),
            (OK.replace("stress = 1e-4", "stress = 1e-4\nrestitution = 0.3\ndamping_ratio = 0"), 0.5, vec![]),
            (
                OK.replace("[particles]", "[material]\nrestitution = 0.5\n[particles]")
                    + "[numerics]\ndamping_ratio = 0\n",
                0.5,
                vec![],
            ),
            (
                OK.replace("stress = 1e-4", "stress = 0.05"),
                0.5,
                vec!["stage 1 (isotropic): stress 0.05 E is above 0.01 E"],
            ),
            (si.replace("STRESS", "7e6"), 0.5e-3, vec!["stage 2 (triaxial): strain_rate = 1e-7 1/s is below 1e-6"]),
            (
                si.replace("STRESS", "1e-4"),
                0.5e-3,
                vec!["stage 1 (isotropic): stress = 0.0001 Pa is below 1 Pa", "strain_rate = 1e-7 1/s"],
            ),
        ];
        for (text, r_src, want) in table {
            let sc = Scene::parse(&text, "s.toml", PathBuf::new()).expect(&text);
            let door = Door::new(&sc, r_src).unwrap();
            let r = resolve(&sc, door, 0.5).unwrap();
            assert_eq!(r.warnings.len(), want.len(), "{text}: {:?}", r.warnings);
            for (w, frag) in r.warnings.iter().zip(want) {
                assert!(w.contains(frag), "{w:?} lacks {frag:?}");
            }
        }
    }

    #[test]
    fn the_step_follows_the_particles_smallest_radius() {
        // Δt̃ = 0.3·2·R̃_min, whatever R̃_min the packing has (the resume defect: it was taken
        // as 0.5 when the particles were not at hand)
        for r_min in [0.5, 0.25, 1.7] {
            let r = resolved(OK, r_min).unwrap();
            assert_eq!(r.dt, 0.3 * dimdem_core::dt_crit_paper_tilde(r_min));
            assert_eq!(r.r_min, r_min);
        }
    }

    #[test]
    fn si_values_are_made_dimensionless_with_l0_from_the_particles() {
        let t = "units = \"si\"\n[material]\ndensity = 2500.0\nyoungs_modulus = 70e9\n[particles]\npacking = \"p.csv\"\n[[stage]]\nkind = \"isotropic\"\nstress = 7e6\nstrain_rate = 5291.0\n[[stage]]\nkind = \"triaxial\"\nstrain_rate = 52.9\nuntil_axial_strain = 0.01\n";
        let sc = Scene::parse(t, "s.toml", PathBuf::new()).unwrap();
        // a packing in metres with R_min = 0.5 mm: L0 = 1 mm
        let door = Door::new(&sc, 0.5e-3).unwrap();
        let l0 = door.scales.unwrap().l0().0;
        assert!((l0 - 1e-3).abs() < 1e-18);
        let r = resolve(&sc, door, 0.5).unwrap();
        let t0 = 1e-3 * (2500.0f64 / 70e9).sqrt();
        assert!((r.stages[0].stress - 1e-4).abs() < 1e-18);
        assert!((r.stages[0].strain_rate - 5291.0 * t0).abs() < 1e-15);
        assert!((r.stages[1].strain_rate - 52.9 * t0).abs() < 1e-17);
        assert_eq!(r.stages[1].lateral_stress, r.stages[0].stress);
    }
}
