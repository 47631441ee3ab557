//! What a `[[stage]]` as written says, whatever its kind: its kind, the keys every kind
//! shares (`max_steps`, the damping, `ramp_strain`, the cyclic keys), and the transformations a
//! derived scene applies to it (rates and stresses scaled, a stress inherited).

use super::*;

impl StageSpec {
    /// The stage's kind.
    pub fn kind(&self) -> StageKind {
        match self {
            Self::Isotropic { .. } => StageKind::Isotropic,
            Self::Triaxial { .. } => StageKind::Triaxial,
            Self::ConstantVolume { .. } => StageKind::ConstantVolume,
            Self::Oedometric { .. } => StageKind::Oedometric,
            Self::ConstantP { .. } => StageKind::ConstantP,
            Self::TrueTriaxial { .. } => StageKind::TrueTriaxial,
            Self::SimpleShear { .. } => StageKind::SimpleShear,
            Self::Deformation { .. } => StageKind::Deformation,
            Self::Relax { .. } => StageKind::Relax,
        }
    }
    /// The step budget, for derived scenes (a sweep that changes the step).
    pub fn max_steps_mut(&mut self) -> &mut Option<i64> {
        match self {
            Self::Isotropic { max_steps, .. }
            | Self::Triaxial { max_steps, .. }
            | Self::ConstantVolume { max_steps, .. }
            | Self::Oedometric { max_steps, .. }
            | Self::ConstantP { max_steps, .. }
            | Self::TrueTriaxial { max_steps, .. }
            | Self::SimpleShear { max_steps, .. }
            | Self::Deformation { max_steps, .. }
            | Self::Relax { max_steps, .. } => max_steps,
        }
    }
    /// ξ of this stage as written (`None`: the `[numerics]` one).
    pub fn damping_ratio_mut(&mut self) -> &mut Option<f64> {
        match self {
            Self::Isotropic { damping_ratio, .. }
            | Self::Triaxial { damping_ratio, .. }
            | Self::ConstantVolume { damping_ratio, .. }
            | Self::Oedometric { damping_ratio, .. }
            | Self::ConstantP { damping_ratio, .. }
            | Self::TrueTriaxial { damping_ratio, .. }
            | Self::SimpleShear { damping_ratio, .. }
            | Self::Deformation { damping_ratio, .. }
            | Self::Relax { damping_ratio, .. } => damping_ratio,
        }
    }
    /// ξ of this stage as written.
    pub fn damping_ratio(&self) -> Option<f64> {
        self.clone().damping_ratio_mut().to_owned()
    }
    /// α_l of this stage as written (`None`: the `[numerics]` one).
    pub fn local_damping_mut(&mut self) -> &mut Option<f64> {
        match self {
            Self::Isotropic { local_damping, .. }
            | Self::Triaxial { local_damping, .. }
            | Self::ConstantVolume { local_damping, .. }
            | Self::Oedometric { local_damping, .. }
            | Self::ConstantP { local_damping, .. }
            | Self::TrueTriaxial { local_damping, .. }
            | Self::SimpleShear { local_damping, .. }
            | Self::Deformation { local_damping, .. }
            | Self::Relax { local_damping, .. } => local_damping,
        }
    }
    /// α_l of this stage as written.
    pub fn local_damping(&self) -> Option<f64> {
        self.clone().local_damping_mut().to_owned()
    }
    /// e of this stage as written (`None`: the `[material]` one).
    pub fn restitution_mut(&mut self) -> &mut Option<f64> {
        match self {
            Self::Isotropic { restitution, .. }
            | Self::Triaxial { restitution, .. }
            | Self::ConstantVolume { restitution, .. }
            | Self::Oedometric { restitution, .. }
            | Self::ConstantP { restitution, .. }
            | Self::TrueTriaxial { restitution, .. }
            | Self::SimpleShear { restitution, .. }
            | Self::Deformation { restitution, .. }
            | Self::Relax { restitution, .. } => restitution,
        }
    }
    /// e of this stage as written.
    pub fn restitution(&self) -> Option<f64> {
        self.clone().restitution_mut().to_owned()
    }
    /// The step budget as written.
    pub fn max_steps(&self) -> Option<i64> {
        self.clone().max_steps_mut().to_owned()
    }
    /// The ramp strain of a strain-controlled stage (`None` for the kinds that have none), for
    /// derived scenes (a sweep's ramp knob).
    pub fn ramp_strain_mut(&mut self) -> Option<&mut Option<f64>> {
        match self {
            Self::Triaxial { ramp_strain, .. }
            | Self::ConstantVolume { ramp_strain, .. }
            | Self::Oedometric { ramp_strain, .. }
            | Self::ConstantP { ramp_strain, .. }
            | Self::TrueTriaxial { ramp_strain, .. }
            | Self::SimpleShear { ramp_strain, .. } => Some(ramp_strain),
            _ => None,
        }
    }
    /// The strain over which a strain-controlled stage ramps its rate up, as written.
    pub fn ramp_strain(&self) -> Option<f64> {
        match *self {
            Self::Triaxial { ramp_strain, .. }
            | Self::ConstantVolume { ramp_strain, .. }
            | Self::Oedometric { ramp_strain, .. }
            | Self::ConstantP { ramp_strain, .. }
            | Self::TrueTriaxial { ramp_strain, .. }
            | Self::SimpleShear { ramp_strain, .. } => ramp_strain,
            _ => None,
        }
    }
    /// The cyclic keys of a strain-controlled stage.
    pub fn cyclic(&self) -> Option<CyclicKeys> {
        match *self {
            Self::Triaxial { cycles, amplitude, stress_amplitude, .. }
            | Self::ConstantVolume { cycles, amplitude, stress_amplitude, .. }
            | Self::Oedometric { cycles, amplitude, stress_amplitude, .. }
            | Self::ConstantP { cycles, amplitude, stress_amplitude, .. }
            | Self::SimpleShear { cycles, amplitude, stress_amplitude, .. } => {
                Some((cycles, amplitude, stress_amplitude))
            }
            _ => None,
        }
    }
    /// Every strain rate the stage writes (`strain_rate`, `shear_rate`, `servo_max_rate`, the
    /// velocity gradient) mapped by `f`, in the file's units; a duration scales inversely, so
    /// the stage keeps its strain. A rate left to its default is not written, and stays the
    /// default.
    pub fn map_rates(&mut self, f: impl Fn(f64) -> f64) {
        match self {
            Self::Isotropic { strain_rate, .. } => *strain_rate = strain_rate.map(&f),
            Self::Triaxial { strain_rate, servo_max_rate, .. }
            | Self::ConstantP { strain_rate, servo_max_rate, .. }
            | Self::TrueTriaxial { strain_rate, servo_max_rate, .. } => {
                *strain_rate = f(*strain_rate);
                *servo_max_rate = servo_max_rate.map(&f);
            }
            Self::ConstantVolume { strain_rate, .. } | Self::Oedometric { strain_rate, .. } => {
                *strain_rate = f(*strain_rate);
            }
            Self::SimpleShear { shear_rate, servo_max_rate, .. } => {
                *shear_rate = f(*shear_rate);
                *servo_max_rate = servo_max_rate.map(&f);
            }
            Self::Deformation { velocity_gradient, duration, servo_max_rate, .. } => {
                let scale = f(1.0);
                for x in velocity_gradient.iter_mut().flatten() {
                    *x = f(*x);
                }
                if scale != 0.0 {
                    *duration /= scale;
                }
                *servo_max_rate = servo_max_rate.map(&f);
            }
            Self::Relax { .. } => {}
        }
    }
    /// A stress the stage takes from the last isotropic stage before it when it gives none
    /// (a triaxial `lateral_stress`, a `mean_stress`, a drained simple shear's
    /// `normal_stress`), written as `stress`, so that the stage stands without that one (a
    /// sweep runs the shear stages of a scene from packings prepared once).
    pub fn inherit_stress(&mut self, stress: f64) {
        match self {
            Self::Triaxial { lateral_stress: s, .. }
            | Self::ConstantP { mean_stress: s, .. }
            | Self::TrueTriaxial { mean_stress: s, .. } => {
                s.get_or_insert(stress);
            }
            Self::SimpleShear { normal_stress, constant_volume, .. } if *constant_volume != Some(true) => {
                normal_stress.get_or_insert(stress);
            }
            _ => {}
        }
    }
    /// The target stress of an isotropic stage.
    pub fn isotropic_stress(&self) -> Option<f64> {
        match self {
            Self::Isotropic { stress, .. } => Some(*stress),
            _ => None,
        }
    }
    /// Every stress the stage writes mapped by `f`, in the file's units.
    pub fn map_stresses(&mut self, f: impl Fn(f64) -> f64) {
        match self {
            Self::Isotropic { stress, .. } => *stress = f(*stress),
            Self::Triaxial { lateral_stress, stress_amplitude, .. } => {
                *lateral_stress = lateral_stress.map(&f);
                *stress_amplitude = stress_amplitude.map(&f);
            }
            Self::ConstantVolume { stress_amplitude, .. } | Self::Oedometric { stress_amplitude, .. } => {
                *stress_amplitude = stress_amplitude.map(&f);
            }
            Self::ConstantP { mean_stress, stress_amplitude, .. } => {
                *mean_stress = mean_stress.map(&f);
                *stress_amplitude = stress_amplitude.map(&f);
            }
            Self::TrueTriaxial { mean_stress, .. } => *mean_stress = mean_stress.map(&f),
            Self::SimpleShear { normal_stress, stress_amplitude, .. } => {
                *normal_stress = normal_stress.map(&f);
                *stress_amplitude = stress_amplitude.map(&f);
            }
            Self::Deformation { stress: Some(st), .. } => {
                for x in [&mut st.xx, &mut st.yy, &mut st.zz, &mut st.yz, &mut st.xz, &mut st.xy] {
                    *x = x.map(&f);
                }
            }
            Self::Deformation { stress: None, .. } | Self::Relax { .. } => {}
        }
    }
}
