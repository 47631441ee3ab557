//! The checks of a scene's keys, each where it is written: the material, the particles, the
//! numerics and every stage, with the kernel's own rules where it has them; they fill the
//! typed views of [`Scene`] (defaults applied, file units).

use super::*;

impl Scene {
    /// Checks every key and fills the typed views (defaults applied, file units).
    pub(super) fn check(&mut self) -> Result<(), InputError> {
        let k = self.keys.clone();
        let m = &k.material;
        self.si = match k.units {
            Units::Dimensionless => {
                for (key, v) in [("density", m.density), ("youngs_modulus", m.youngs_modulus)] {
                    if v.is_some() {
                        return Err(self.error(
                            Key::of("material", key),
                            "has no meaning with units = \"dimensionless\" (rho = E = 1); use units = \"si\"",
                        ));
                    }
                }
                None
            }
            Units::Si => Some((
                self.require(Key::of("material", "density"), m.density)?,
                self.require(Key::of("material", "youngs_modulus"), m.youngs_modulus)?,
            )),
        };
        let d = Material::default();
        self.material = Material {
            poisson: m.poisson.unwrap_or(d.poisson),
            friction: m.friction.unwrap_or(d.friction),
            rolling_friction: m.rolling_friction.unwrap_or(d.rolling_friction),
            restitution: m.restitution.unwrap_or(d.restitution),
        };
        if self.material.rolling_friction > 0.0 && self.material.friction == 0.0 {
            return Err(self.error(
                Key::of("material", "rolling_friction"),
                "> 0 needs friction > 0: without friction the spheres do not spin".to_string(),
            ));
        }
        self.particles = self.check_particles(&k.particles)?;
        self.numerics = self.check_numerics(&k.numerics)?;
        self.numerics.vtk_every = match k.output.vtk_every {
            Some(v) if v >= 1 => Some(v as u64),
            Some(v) => return Err(self.error(Key::of("output", "vtk_every"), format!("= {v}: must be >= 1"))),
            None => None,
        };
        // the kernel's own validation of what the scene gives it, mapped back to the keys
        self.params().validate().map_err(|e| self.config_error(e))?;
        self.check_stages(&k.stages)
    }

    fn positive(&self, key: Key<'_>, v: Option<f64>) -> Result<Option<f64>, InputError> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Err(self.error(key, format!("= {}: must be a finite number > 0", Number(x))))
            }
            v => Ok(v),
        }
    }

    fn require(&self, key: Key<'_>, v: Option<f64>) -> Result<f64, InputError> {
        match self.positive(key, v)? {
            Some(x) => Ok(x),
            None => Err(self.error(key, "is required: a finite number > 0")),
        }
    }

    fn max_steps(&self, i: usize, v: Option<i64>) -> Result<u64, InputError> {
        match v {
            Some(k) if k >= 1 => Ok(k as u64),
            Some(k) => Err(self.error(Key::stage(i, "max_steps"), format!("= {k}: must be >= 1"))),
            None => Ok(DEFAULT_MAX_STEPS),
        }
    }

    /// Cundall's local damping α_l: 0 <= α_l < 1 (at 1 a force along the motion would vanish).
    fn local_damping(&self, key: Key<'_>, a: f64) -> Result<(), InputError> {
        if a.is_finite() && (0.0..1.0).contains(&a) {
            return Ok(());
        }
        Err(self.error(
            key,
            format!("= {}: allowed 0 <= local_damping < 1 (Yade scripts use 0.05 to 0.4, PFC 0.7)", Number(a)),
        ))
    }

    /// A stage's restitution e: the kernel's rule for `[material] restitution` (0 < e <= 1).
    fn restitution(&self, key: Key<'_>, e: f64) -> Result<(), InputError> {
        match (dimdem_core::Material { restitution: e, ..dimdem_core::Material::default() }).validate() {
            Ok(()) => Ok(()),
            Err(_) => Err(self.error(key, format!("= {}: allowed 0 < restitution <= 1 (1: no dashpots)", Number(e)))),
        }
    }

    fn ufr(&self, i: usize, v: Option<f64>) -> Result<(), InputError> {
        match v {
            Some(u) if !(u.is_finite() && u > 0.0 && u < 1.0) => {
                Err(self.error(Key::stage(i, "ufr_below"), format!("= {}: allowed 0 < ufr_below < 1", Number(u))))
            }
            _ => Ok(()),
        }
    }

    /// A kernel [`ConfigError`] about a value the scene gave, at the key that gave it.
    fn config_error(&self, e: ConfigError) -> InputError {
        let name = match e {
            ConfigError::NonPositive(n) | ConfigError::NonFinite(n) => n,
            ConfigError::OutOfRange { name, .. } => name,
            _ => "",
        };
        let key = match name {
            "poisson" | "friction" | "rolling_friction" | "restitution" => Key::of("material", name),
            "damping_ratio" | "dt_over_dt_c" | "skin" | "safety" | "local_damping" => Key::of("numerics", name),
            _ => return InputError::at(&self.source, None, None, e),
        };
        // the kernel's message names the value itself: show the location, then the message
        let table = if key.table.is_empty() { String::new() } else { format!("[{}]", key.table) };
        InputError::at(&self.source, self.line_of(key), (!table.is_empty()).then_some(table), e)
    }

    fn check_particles(&self, p: &ParticleKeys) -> Result<ParticleSource, InputError> {
        let key = |k| Key::of("particles", k);
        if let Some(file) = &p.packing {
            for (k, set) in [
                ("count", p.count.is_some()),
                ("radius_min", p.radius_min.is_some()),
                ("radius_max", p.radius_max.is_some()),
                ("distribution", p.distribution.is_some()),
                ("radii", p.radii.is_some()),
                ("fractions", p.fractions.is_some()),
                ("radius_median", p.radius_median.is_some()),
                ("log_sigma", p.log_sigma.is_some()),
                ("sizes", p.sizes.is_some()),
                ("passing", p.passing.is_some()),
                ("seed", p.seed.is_some()),
                ("solid_fraction", p.solid_fraction.is_some()),
            ] {
                if set {
                    return Err(self.error(key(k), "cannot be combined with `packing` (the file gives the particles)"));
                }
            }
            let cell = match &p.cell {
                None => None,
                Some(v) if v.len() == 3 && v.iter().all(|x| x.is_finite() && *x > 0.0) => Some([v[0], v[1], v[2]]),
                Some(v) => {
                    return Err(
                        self.error(key("cell"), format!("= {v:?}: must be [lx, ly, lz], three finite numbers > 0"))
                    )
                }
            };
            let scale = self.positive(key("packing_scale"), p.packing_scale)?.unwrap_or(1.0);
            return Ok(ParticleSource::File { path: PathBuf::from(file), cell, scale });
        }
        for (k, set) in [("cell", p.cell.is_some()), ("packing_scale", p.packing_scale.is_some())] {
            if set {
                return Err(self.error(key(k), "has a meaning only with `packing = \"file\"`"));
            }
        }
        let count = match p.count {
            Some(n) if n >= 2 => n as usize,
            Some(n) => return Err(self.error(key("count"), format!("= {n}: at least 2 spheres"))),
            None => return Err(self.error(key("count"), "is required (or give `packing = \"file\"`)")),
        };
        let distribution = Distribution::from_keys(&DistributionKeys {
            kind: p.distribution.as_deref(),
            radius_min: p.radius_min,
            radius_max: p.radius_max,
            radii: p.radii.as_deref(),
            fractions: p.fractions.as_deref(),
            radius_median: p.radius_median,
            log_sigma: p.log_sigma,
            sizes: p.sizes.as_deref(),
            passing: p.passing.as_deref(),
        })
        .map_err(|e| self.error(key(e.key), e.message))?;
        let seed = match p.seed {
            Some(s) if s >= 0 => s as u64,
            Some(s) => return Err(self.error(key("seed"), format!("= {s}: must be >= 0"))),
            None => 1,
        };
        let phi = p.solid_fraction.unwrap_or(DEFAULT_SOLID_FRACTION);
        if !(phi > 0.0 && phi <= 0.35) {
            return Err(self.error(
                key("solid_fraction"),
                format!("= {}: a generated loose packing needs 0 < solid_fraction <= 0.35", Number(phi)),
            ));
        }
        Ok(ParticleSource::Generate { count, distribution, seed, solid_fraction: phi })
    }

    fn check_numerics(&self, n: &NumericsKeys) -> Result<Numerics, InputError> {
        let key = |k| Key::of("numerics", k);
        let dt_over_dt_c = n.dt_over_dt_c.unwrap_or(DEFAULT_DT_OVER_DT_C);
        let time_step = match n.time_step.unwrap_or_default() {
            StepKind::Fixed => {
                if n.safety.is_some() {
                    return Err(self.error(key("safety"), "has a meaning only with time_step = \"adaptive\""));
                }
                TimeStep::FractionOfPaper(dt_over_dt_c)
            }
            StepKind::Adaptive => {
                if n.dt_over_dt_c.is_some() {
                    return Err(self.error(
                        key("dt_over_dt_c"),
                        "has no meaning with time_step = \"adaptive\" (the step follows the contacts' bound; give `safety`)",
                    ));
                }
                if n.stability == Some(Stability::Paper) {
                    return Err(self.error(
                        key("stability"),
                        "= \"paper\" cannot hold an adaptive step, which is checked against the contacts' rigorous bound: remove it or give \"rigorous\"",
                    ));
                }
                TimeStep::Adaptive { safety: n.safety.unwrap_or(dimdem_core::ADAPTIVE_SAFETY) }
            }
        };
        let stability = match time_step {
            TimeStep::Adaptive { .. } => StabilityPolicy::Rigorous,
            _ => StabilityPolicy::from(n.stability.unwrap_or_default()),
        };
        if stability == StabilityPolicy::Paper && dt_over_dt_c > 1.0 {
            return Err(self.error(
                key("dt_over_dt_c"),
                format!("= {}: exceeds the paper's stability bound dt_c = 2 R_min sqrt(rho/E) (allowed <= 1 with stability = \"paper\"; \"rigorous\" checks the contacts instead)", Number(dt_over_dt_c)),
            ));
        }
        let precision = n.precision.unwrap_or_default();
        let math = n.math.unwrap_or_default();
        if math == Math::Micromath && precision == Precision::F64 {
            return Err(self.error(key("math"), "= \"micromath\" needs precision = \"f32\" (micromath is f32 only)"));
        }
        let local_damping = n.local_damping.unwrap_or(0.0);
        self.local_damping(key("local_damping"), local_damping)?;
        let output_every = match n.output_every {
            Some(k) if k >= 1 => k as u64,
            Some(k) => return Err(self.error(key("output_every"), format!("= {k}: must be >= 1"))),
            None => DEFAULT_OUTPUT_EVERY,
        };
        Ok(Numerics {
            damping_ratio: n.damping_ratio.unwrap_or(dimdem_core::DEFAULT_DAMPING_RATIO),
            damp_rotations: n.damp_rotations.unwrap_or(false),
            local_damping,
            dt_over_dt_c,
            time_step,
            stability,
            precision,
            math,
            output_every,
            skin: n.skin.unwrap_or(dimdem_core::DEFAULT_SKIN),
            vtk_every: None,
        })
    }

    /// Every stage, in order: the keys all kinds share, then its kind's.
    fn check_stages(&self, stages: &[StageSpec]) -> Result<(), InputError> {
        if stages.is_empty() {
            return Err(self.error(Key::of("", "stage"), "list is empty: give at least one [[stage]]"));
        }
        let mut isotropic_before = false;
        for (i, st) in stages.iter().enumerate() {
            self.check_shared(i, st)?;
            self.check_kind(i, st, isotropic_before)?;
            isotropic_before |= matches!(st, StageSpec::Isotropic { .. });
        }
        Ok(())
    }

    /// A key that must be a finite number.
    fn finite(&self, key: Key<'_>, x: f64) -> Result<(), InputError> {
        if x.is_finite() {
            Ok(())
        } else {
            Err(self.error(key, "must be a finite number"))
        }
    }

    /// A stress that may default to the last isotropic stage's (`isotropic_before`: there is one).
    fn inherited(&self, key: Key<'_>, v: Option<f64>, isotropic_before: bool) -> Result<(), InputError> {
        self.positive(key, v)?;
        if v.is_none() && !isotropic_before {
            return Err(self.error(key, "is required (no earlier isotropic stage to take it from)"));
        }
        Ok(())
    }

    /// The keys every kind of stage `i` has: its budget, ξ, α_l and e.
    fn check_shared(&self, i: usize, st: &StageSpec) -> Result<(), InputError> {
        let key = |k| Key::stage(i, k);
        self.max_steps(i, st.max_steps())?;
        if let Some(xi) = st.damping_ratio() {
            if !(xi.is_finite() && xi >= 0.0) {
                return Err(
                    self.error(key("damping_ratio"), format!("= {}: allowed a finite damping ratio >= 0", Number(xi)))
                );
            }
        }
        if let Some(a) = st.local_damping() {
            self.local_damping(key("local_damping"), a)?;
        }
        if let Some(e) = st.restitution() {
            self.restitution(key("restitution"), e)?;
        }
        Ok(())
    }

    /// The keys of stage `i`'s kind (`isotropic_before`: an earlier isotropic stage gives the
    /// stresses a later stage may leave out).
    fn check_kind(&self, i: usize, st: &StageSpec, isotropic_before: bool) -> Result<(), InputError> {
        let key = |k| Key::stage(i, k);
        let inherited = |k, v| self.inherited(key(k), v, isotropic_before);
        match st {
            StageSpec::Isotropic { stress, strain_rate, ufr_below, .. } => {
                self.require(key("stress"), Some(*stress))?;
                self.positive(key("strain_rate"), *strain_rate)?;
                self.ufr(i, *ufr_below)?;
            }
            StageSpec::Triaxial { strain_rate, until_axial_strain, lateral_stress, servo_max_rate, .. } => {
                self.check_driven(i, st, ("strain_rate", *strain_rate), ("until_axial_strain", *until_axial_strain))?;
                inherited("lateral_stress", *lateral_stress)?;
                self.positive(key("servo_max_rate"), *servo_max_rate)?;
            }
            StageSpec::ConstantVolume { strain_rate, until_axial_strain, .. }
            | StageSpec::Oedometric { strain_rate, until_axial_strain, .. } => {
                self.check_driven(i, st, ("strain_rate", *strain_rate), ("until_axial_strain", *until_axial_strain))?;
            }
            StageSpec::ConstantP { strain_rate, until_axial_strain, mean_stress, servo_max_rate, .. } => {
                self.check_driven(i, st, ("strain_rate", *strain_rate), ("until_axial_strain", *until_axial_strain))?;
                inherited("mean_stress", *mean_stress)?;
                self.positive(key("servo_max_rate"), *servo_max_rate)?;
            }
            StageSpec::TrueTriaxial { b, strain_rate, until_axial_strain, mean_stress, servo_max_rate, .. } => {
                let until = Some(*until_axial_strain);
                self.check_driven(i, st, ("strain_rate", *strain_rate), ("until_axial_strain", until))?;
                if *strain_rate < 0.0 {
                    return Err(self.error(
                        key("strain_rate"),
                        "< 0: a true triaxial stage loads z as the major axis (compression positive)",
                    ));
                }
                if !(0.0..=1.0).contains(b) {
                    return Err(self.error(key("b"), format!("= {}: allowed 0 <= b <= 1", Number(*b))));
                }
                inherited("mean_stress", *mean_stress)?;
                self.positive(key("servo_max_rate"), *servo_max_rate)?;
            }
            StageSpec::SimpleShear { .. } => self.check_simple_shear(i, st, isotropic_before)?,
            StageSpec::Deformation { .. } => self.check_deformation(i, st)?,
            StageSpec::Relax { max_steps, ufr_below, .. } => {
                self.ufr(i, *ufr_below)?;
                if max_steps.is_none() && ufr_below.is_none() {
                    return Err(self.error(key("max_steps"), "is required for a relax stage (or give ufr_below)"));
                }
            }
        }
        Ok(())
    }

    /// The rate and the end of strain-controlled stage `i`: `until` of the rate's sign (|e| <
    /// 1), or the cyclic keys; a ramp ends before either.
    fn check_driven(
        &self,
        i: usize,
        st: &StageSpec,
        (rate_key, rate): (&'static str, f64),
        (until_key, until): (&'static str, Option<f64>),
    ) -> Result<(), InputError> {
        let key = |k| Key::stage(i, k);
        self.finite(key(rate_key), rate)?;
        if rate == 0.0 {
            return Err(self
                .error(key(rate_key), "= 0: a strain-controlled stage needs a non-zero rate (compression positive)"));
        }
        let cyclic = st.cyclic().unwrap_or((None, None, None));
        self.check_cycles(i, cyclic, until_key, until.is_some())?;
        let ramp = self.positive(key("ramp_strain"), st.ramp_strain())?;
        if cyclic.0.is_some() {
            return match (ramp, cyclic.1) {
                (Some(r), Some(a)) => self.ramp_room(i, r, a, "amplitude"),
                _ => Ok(()),
            };
        }
        let Some(e) = until else {
            return Err(self.error(key(until_key), "is required (or give cycles and amplitude)"));
        };
        self.finite(key(until_key), e)?;
        if !(e != 0.0 && e.signum() == rate.signum() && e.abs() < 1.0) {
            return Err(
                self.error(key(until_key), format!("= {}: must have the sign of {rate_key} and |e| < 1", Number(e)))
            );
        }
        ramp.map_or(Ok(()), |r| self.ramp_room(i, r, e, until_key))
    }

    /// Stage `i`'s ramp `r` ends before the strain `bound` (its target, or its amplitude) of
    /// the key `name`.
    fn ramp_room(&self, i: usize, r: f64, bound: f64, name: &str) -> Result<(), InputError> {
        if r < bound.abs() {
            Ok(())
        } else {
            Err(self.error(
                Key::stage(i, "ramp_strain"),
                format!("= {}: must be below |{name}| = {}", Number(r), Number(bound.abs())),
            ))
        }
    }

    /// A simple shear, stage `i`: its plane, its rate and γ (or cycles), its normal stress or
    /// constant volume.
    fn check_simple_shear(&self, i: usize, st: &StageSpec, isotropic_before: bool) -> Result<(), InputError> {
        let StageSpec::SimpleShear {
            shear_rate,
            plane,
            normal_stress,
            constant_volume,
            until_shear_strain,
            servo_max_rate,
            ..
        } = st
        else {
            return Ok(());
        };
        let key = |k| Key::stage(i, k);
        if let Some(p) = plane {
            if parse_plane(p).is_none() {
                return Err(self.error(
                    key("plane"),
                    format!("= \"{p}\": allowed \"xy\", \"xz\", \"yx\", \"yz\", \"zx\", \"zy\" (motion, then normal)"),
                ));
            }
        }
        self.finite(key("shear_rate"), *shear_rate)?;
        if *shear_rate == 0.0 {
            return Err(self.error(key("shear_rate"), "= 0: a simple shear stage needs a non-zero rate"));
        }
        let cyclic = st.cyclic().unwrap_or((None, None, None));
        self.check_cycles(i, cyclic, "until_shear_strain", until_shear_strain.is_some())?;
        if cyclic.0.is_none() {
            let Some(g) = *until_shear_strain else {
                return Err(self.error(key("until_shear_strain"), "is required (or give cycles and amplitude)"));
            };
            self.finite(key("until_shear_strain"), g)?;
            if !(g != 0.0 && g.signum() == shear_rate.signum() && g.abs() <= 100.0) {
                return Err(self.error(
                    key("until_shear_strain"),
                    format!("= {}: must have the sign of shear_rate and |g| <= 100", Number(g)),
                ));
            }
        }
        if *constant_volume == Some(true) {
            if normal_stress.is_some() {
                return Err(self.error(
                    key("normal_stress"),
                    "cannot be combined with constant_volume = true (the normal length is held)",
                ));
            }
        } else {
            self.inherited(key("normal_stress"), *normal_stress, isotropic_before)?;
        }
        self.positive(key("servo_max_rate"), *servo_max_rate)?;
        Ok(())
    }

    /// A deformation, stage `i`: a finite velocity gradient, a duration, held normal stresses
    /// in compression.
    fn check_deformation(&self, i: usize, st: &StageSpec) -> Result<(), InputError> {
        let StageSpec::Deformation { velocity_gradient, stress, duration, servo_max_rate, .. } = st else {
            return Ok(());
        };
        let key = |k| Key::stage(i, k);
        for x in velocity_gradient.iter().flatten() {
            self.finite(key("velocity_gradient"), *x)?;
        }
        self.require(key("duration"), Some(*duration))?;
        for (ci, cj, v, name) in stress.map(|s| s.components()).unwrap_or_default() {
            if !v.is_finite() {
                return Err(self.error(key("stress"), format!("`{name}` must be a finite number")));
            }
            // cohesionless spheres carry no tension: a held normal stress is a compression
            // (shear components take either sign)
            if ci == cj && v <= 0.0 {
                return Err(self.error(
                    key("stress"),
                    format!(
                        "`{name}` = {}: a held normal stress must be > 0 (compression positive; cohesionless spheres carry no tension)",
                        Number(v)
                    ),
                ));
            }
        }
        self.positive(key("servo_max_rate"), *servo_max_rate)?;
        Ok(())
    }

    /// The cyclic keys of stage `i`: `cycles` ≥ 1 with exactly one of `amplitude` and
    /// `stress_amplitude` (> 0), and no `until_*` strain; neither amplitude without `cycles`.
    fn check_cycles(
        &self,
        i: usize,
        (cycles, amp, samp): CyclicKeys,
        until: &str,
        has_until: bool,
    ) -> Result<(), InputError> {
        let key = |k| Key::stage(i, k);
        self.positive(key("amplitude"), amp)?;
        self.positive(key("stress_amplitude"), samp)?;
        match cycles {
            None => {
                for (k, set) in [("amplitude", amp.is_some()), ("stress_amplitude", samp.is_some())] {
                    if set {
                        return Err(self.error(key(k), "needs `cycles` (the number of full cycles)"));
                    }
                }
                Ok(())
            }
            Some(n) if !(1..=1_000_000).contains(&n) => {
                Err(self.error(key("cycles"), format!("= {n}: allowed 1 to 1000000")))
            }
            Some(_) => {
                if has_until {
                    return Err(self.error(key(until), "cannot be combined with `cycles` (the cycles end the stage)"));
                }
                match (amp, samp) {
                    (Some(_), Some(_)) => {
                        Err(self.error(key("stress_amplitude"), "cannot be combined with `amplitude`: give one"))
                    }
                    (None, None) => {
                        Err(self.error(key("amplitude"), "is required with `cycles` (or give stress_amplitude)"))
                    }
                    _ => Ok(()),
                }
            }
        }
    }
}
