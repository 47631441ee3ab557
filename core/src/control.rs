//! Loading of the periodic cell: each axis strain-rate-controlled or stress-controlled by a
//! servo (docs/PHYSICS.md §5).
//!
//! Signs follow geomechanics: a positive rate shortens the axis (ε̇̃ > 0 is compression, the
//! side evolves as h(t̃) = h₀·exp(−ε̇̃·t̃)), a positive stress target is compressive.
//!
//! ## The servo
//! A stress-controlled axis k gets the rate (proportional–integral on the stress error
//! e = σ̃*_k − σ̃_kk, compression positive)
//!
//! ```text
//! ε̇̃_k = e/(M_k·τ_k) + (1/(τ_i·M_k·τ_k))·∫e dt̃,  clamped to ±ε̇̃_max,
//! τ_k = max(β·h_k/c_k, 20·Δt̃),  c_k = √(M_k/φ),  τ_i = 4·τ_k,
//! ```
//!
//! where M_k = (1/V)·Σ_c |d|²·(k_n·n_k⁴ + k_t·n_k²·(1 − n_k²)) is the packing's current
//! affine stiffness for a strain of axis k (units of E), h_k the side (L0), φ the solid
//! fraction (the packing's dimensionless density) and β = [`ServoGains::relaxation`] the
//! closing time in wave crossings of the cell. Every factor is dimensionless, so the servo
//! closes the error in the same number of wave crossings whatever ρ, E, L0, the particle
//! count or the stress level; the affine M_k is an upper bound of the real (relaxed)
//! stiffness, so the loop is never faster than designed; τ ≥ 20·Δt̃ keeps the discrete loop
//! far from its own stability limit, and the PI pair is critically damped against the affine
//! stiffness (damping ratio √g when the real stiffness is g·M_k, g ≤ 1). With no contacts (M_k = 0) the axis moves at ±ε̇̃_max
//! toward the target. The integral term only accumulates while the rate is not clamped
//! (no wind-up).

/// One contact's part of V·M_k, the affine stiffness of axis k (see the module docs):
/// |d|²·n_k²·(k_n·n_k² + k_t·(1 − n_k²)), from |d|², the normal's component n_k and the contact
/// stiffnesses. [`crate::World`] sums it over the contacts while an axis is servo-controlled.
#[inline(always)]
pub fn affine_modulus_term<R: crate::Real>(d2: R, n_k: R, k_n: R, k_t: R) -> R {
    let n2 = n_k * n_k;
    d2 * n2 * (k_n * n2 + k_t * (R::ONE - n2))
}

/// One contact's part of V·M_ij, the affine stiffness of the tensor shear component (i, j)
/// (ε_ij = ε_ji = e): |d|²·(2·k_n·a²·b² + k_t·((a² + b²)/2 − 2·a²·b²)) with a = n_i, b = n_j,
/// the symmetric part of dσ_ij/dε_ij for a contact that follows the affine strain.
#[inline(always)]
pub fn affine_shear_modulus_term<R: crate::Real>(d2: R, a: R, b: R, k_n: R, k_t: R) -> R {
    let (a2, b2) = (a * a, b * b);
    let ab = a2 * b2;
    let two = R::ONE + R::ONE;
    d2 * (two * k_n * ab + k_t * ((a2 + b2) * R::HALF - two * ab))
}

/// How one axis of the cell is driven (dimensionless; compression positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AxisControl {
    /// Fixed log-strain rate ε̇̃ (1/T0); 0 holds the side.
    Rate(f64),
    /// Servo to the normal stress `target` (units of E) with |ε̇̃| ≤ `max_rate`.
    Stress {
        /// σ̃* (compression positive)
        target: f64,
        /// ε̇̃_max > 0
        max_rate: f64,
    },
}

/// Controls of the cell: the three axes, the three shear components and the spin.
///
/// The velocity gradient L = D + W (extension positive, v = L·x) is built from them:
/// D_kk = −ε̇̃_k (axes, compression positive), D_ij = D_ji = −ε̇̃_ij (`shear`, the tensor
/// shear strain rates of yz, xz, xy, compression positive like the axes: ε̇̃_xy = −γ̇/2 for
/// v_x = γ̇·y), and W the spin: W·x = w × x (`spin` = w, 1/T0). A stress-controlled component
/// is held at σ̃_ij (compression positive; the shear stress resisting v_x = γ̇·y is −σ̃_xy).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellControl {
    /// per-axis control (x, y, z)
    pub axes: [AxisControl; 3],
    /// shear components yz, xz, xy: a tensor strain rate ε̇̃_ij or a stress σ̃_ij
    pub shear: [AxisControl; 3],
    /// spin w (1/T0), the antisymmetric part of L: W·x = w × x
    pub spin: [f64; 3],
    /// a stress path: the targets of the stress-controlled x and y axes follow the measured
    /// σ̃_zz so that the mean stress and b stay as given
    pub path: Option<StressPath>,
}

/// A stress path of a strain-controlled axial (z) stage: the servo targets of x and y are set
/// every step from the measured σ̃_zz so that p̃ = (σ̃_xx + σ̃_yy + σ̃_zz)/3 = `mean` and
/// b = (σ̃_yy − σ̃_xx)/(σ̃_zz − σ̃_xx) = `b`:
/// σ̃_xx* = (3p̃ − (1 + b)·σ̃_zz)/(2 − b), σ̃_yy* = 3p̃ − σ̃_zz − σ̃_xx*. With b = 0 both lateral
/// targets are (3p̃ − σ̃_zz)/2: triaxial compression (or, with a negative rate, extension) at
/// constant p; 0 < b < 1 with z the major axis is a true triaxial path.
///
/// The targets move with σ̃_zz, so the lateral rates carry a feed-forward besides the servo's
/// correction: the rates that keep an isotropic elastic packing on the path,
/// ε̇̃_x = −(1 + b)/(2 − b)·ε̇̃_z and ε̇̃_y = −ε̇̃_z − ε̇̃_x (no volume change at constant p,
/// the deviatoric strain rates in the ratio b) ([`StressPath::feedforward`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressPath {
    /// p̃* (units of E, compression positive)
    pub mean: f64,
    /// b ∈ [0, 1]
    pub b: f64,
}

impl StressPath {
    /// The feed-forward rates of x and y for the axial rate ε̇̃_z (compression positive).
    pub fn feedforward(&self, axial_rate: f64) -> [f64; 2] {
        let x = -(1.0 + self.b) / (2.0 - self.b) * axial_rate;
        [x, -axial_rate - x]
    }
    /// The targets of x and y for a measured σ̃_zz.
    pub fn lateral_targets(&self, szz: f64) -> [f64; 2] {
        let sxx = (3.0 * self.mean - (1.0 + self.b) * szz) / (2.0 - self.b);
        [sxx, 3.0 * self.mean - szz - sxx]
    }
}

/// The axes (i, j) of shear component k (yz, xz, xy).
pub const SHEAR_AXES: [(usize, usize); 3] = [(1, 2), (0, 2), (0, 1)];

impl Default for CellControl {
    fn default() -> Self {
        Self::fixed()
    }
}

impl CellControl {
    /// All sides held (no applied strain): a relaxation stage.
    pub const fn fixed() -> Self {
        Self::axes([AxisControl::Rate(0.0); 3])
    }
    /// The axes as given, no shear, no spin.
    pub const fn axes(axes: [AxisControl; 3]) -> Self {
        Self { axes, shear: [AxisControl::Rate(0.0); 3], spin: [0.0; 3], path: None }
    }
    /// Isotropic compression to σ̃0 on all axes.
    pub const fn isotropic(stress: f64, max_rate: f64) -> Self {
        Self::axes([AxisControl::Stress { target: stress, max_rate }; 3])
    }
    /// Drained triaxial compression: axial (z) rate fixed, lateral stress held (a negative
    /// rate is triaxial extension).
    pub const fn triaxial(axial_rate: f64, lateral_stress: f64, max_rate: f64) -> Self {
        let lat = AxisControl::Stress { target: lateral_stress, max_rate };
        Self::axes([lat, lat, AxisControl::Rate(axial_rate)])
    }
    /// Constant-volume shear: axial rate ε̇̃, lateral sides at −ε̇̃/2 (log strains sum to 0).
    pub const fn constant_volume(axial_rate: f64) -> Self {
        let lat = AxisControl::Rate(-0.5 * axial_rate);
        Self::axes([lat, lat, AxisControl::Rate(axial_rate)])
    }
    /// A stress path at constant mean stress `mean` and `b` (see [`StressPath`]): axial (z)
    /// rate given, x and y held by the servo on the path's targets.
    pub const fn stress_path(axial_rate: f64, mean: f64, b: f64, max_rate: f64) -> Self {
        let lat = AxisControl::Stress { target: mean, max_rate };
        let mut c = Self::axes([lat, lat, AxisControl::Rate(axial_rate)]);
        c.path = Some(StressPath { mean, b });
        c
    }
    /// Oedometric (one-dimensional) compression: axial rate, lateral sides fixed.
    pub const fn oedometric(axial_rate: f64) -> Self {
        Self::axes([AxisControl::Rate(0.0), AxisControl::Rate(0.0), AxisControl::Rate(axial_rate)])
    }
    /// Simple shear v_i = γ̇·x_j in the plane (i, j) (`i ≠ j`, axes 0–2): D_ij = γ̇/2 and the
    /// spin W_ij = γ̇/2; axis j (the normal of the shear plane) under `normal` (a stress for a
    /// drained test, `Rate(0.0)` for constant volume), the other axes held.
    pub fn simple_shear(i: usize, j: usize, shear_rate: f64, normal: AxisControl) -> Self {
        let mut c = Self::fixed();
        let (i, j) = (i.min(2), j.min(2));
        c.axes[j] = normal;
        if let Some(k) = SHEAR_AXES.iter().position(|&(a, b)| (a, b) == (i.min(j), i.max(j))) {
            c.shear[k] = AxisControl::Rate(-0.5 * shear_rate);
            // W_ij = γ̇/2 with W·x = w × x: W_xy = −w_z, W_xz = w_y, W_yz = −w_x
            let m = 3 - i - j;
            let sign = if (i + 1) % 3 == j { -1.0 } else { 1.0 };
            c.spin[m] = sign * 0.5 * shear_rate;
        }
        c
    }
    /// The rate part of a velocity gradient `l` (extension positive, v = L·x): every
    /// component given as a rate. Components named in `stress` ((i, j, σ̃) with i ≤ j) are held
    /// by the servo instead, with |ε̇̃| ≤ `max_rate`; the spin is always L's.
    pub fn from_velocity_gradient(l: &[[f64; 3]; 3], stress: &[(usize, usize, f64)], max_rate: f64) -> Self {
        let mut c = Self::fixed();
        for k in 0..3 {
            c.axes[k] = AxisControl::Rate(-l[k][k]);
        }
        for (k, &(i, j)) in SHEAR_AXES.iter().enumerate() {
            c.shear[k] = AxisControl::Rate(-0.5 * (l[i][j] + l[j][i]));
        }
        c.spin = [0.5 * (l[2][1] - l[1][2]), 0.5 * (l[0][2] - l[2][0]), 0.5 * (l[1][0] - l[0][1])];
        for &(i, j, target) in stress {
            let s = AxisControl::Stress { target, max_rate };
            if i == j && i < 3 {
                c.axes[i] = s;
            } else if let Some(k) = SHEAR_AXES.iter().position(|&(a, b)| (a, b) == (i.min(j), i.max(j))) {
                c.shear[k] = s;
            }
        }
        c
    }
    /// `true` when nothing shears or spins the cell (the axes alone).
    pub fn is_axial(&self) -> bool {
        self.shear.iter().all(|a| *a == AxisControl::Rate(0.0)) && self.spin == [0.0; 3]
    }
    /// Checks that every rate and target is finite and every `max_rate` positive.
    pub fn validate(&self) -> Result<(), crate::ConfigError> {
        for a in self.axes.iter().chain(self.shear.iter()) {
            match *a {
                AxisControl::Rate(r) if !r.is_finite() => return Err(crate::ConfigError::NonFinite("strain_rate")),
                AxisControl::Stress { target, .. } if !target.is_finite() => {
                    return Err(crate::ConfigError::NonFinite("stress"))
                }
                AxisControl::Stress { max_rate, .. } if !(max_rate.is_finite() && max_rate > 0.0) => {
                    return Err(crate::ConfigError::NonPositive("max_rate"))
                }
                _ => {}
            }
        }
        if self.spin.iter().any(|w| !w.is_finite()) {
            return Err(crate::ConfigError::NonFinite("spin"));
        }
        if let Some(p) = self.path {
            if !p.mean.is_finite() {
                return Err(crate::ConfigError::NonFinite("mean_stress"));
            }
            if !(0.0..=1.0).contains(&p.b) {
                return Err(crate::ConfigError::OutOfRange { name: "b", value: p.b, min: 0.0, max: 1.0 });
            }
            let stressed = |a: AxisControl| matches!(a, AxisControl::Stress { .. });
            if !(stressed(self.axes[0]) && stressed(self.axes[1]) && !stressed(self.axes[2])) {
                return Err(crate::ConfigError::Unsupported {
                    name: "path",
                    value: "a stress path needs x and y stress-controlled and z rate-controlled",
                });
            }
        }
        Ok(())
    }
}

/// The loading of one step: the rates of the axes and shear components (compression
/// positive, as [`CellControl`]) and the spin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Flow {
    /// ε̇̃_k of the axes
    pub rates: [f64; 3],
    /// ε̇̃_ij of yz, xz, xy (tensor components)
    pub shear: [f64; 3],
    /// w (1/T0)
    pub spin: [f64; 3],
}

impl Flow {
    /// The velocity gradient L = D + W (extension positive).
    pub fn gradient(&self) -> [[f64; 3]; 3] {
        let mut l = self.stretching();
        let w = self.spin;
        l[0][1] -= w[2];
        l[1][0] += w[2];
        l[0][2] += w[1];
        l[2][0] -= w[1];
        l[1][2] -= w[0];
        l[2][1] += w[0];
        l
    }
    /// The stretching D, L's symmetric part (extension positive).
    pub fn stretching(&self) -> [[f64; 3]; 3] {
        let mut d = [[0.0; 3]; 3];
        for k in 0..3 {
            d[k][k] = -self.rates[k];
        }
        for (k, &(i, j)) in SHEAR_AXES.iter().enumerate() {
            d[i][j] = -self.shear[k];
            d[j][i] = -self.shear[k];
        }
        d
    }
    /// `true` with no shear and no spin: L is diagonal.
    pub fn is_axial(&self) -> bool {
        self.shear == [0.0; 3] && self.spin == [0.0; 3]
    }
    /// The largest |component| of L times Δt̃ may not exceed this for the step to be taken.
    pub fn largest(&self) -> f64 {
        self.rates.iter().chain(self.shear.iter()).chain(self.spin.iter()).fold(0.0f64, |m, x| m.max(x.abs()))
    }
}

/// Dimensionless gains of the servo (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoGains {
    /// β: closing time of the proportional loop in wave crossings of the cell (default 1).
    pub relaxation: f64,
    /// τ_i/τ: integral time over the proportional closing time (default 4: critical damping).
    pub integral_ratio: f64,
}

impl Default for ServoGains {
    fn default() -> Self {
        Self { relaxation: 1.0, integral_ratio: 4.0 }
    }
}

/// The servo's memory for one axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ServoAxis {
    /// accumulated integral term, as a rate (1/T0)
    pub integral: f64,
}

/// Inputs of one servo evaluation (all dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoInput {
    /// target σ̃*
    pub target: f64,
    /// measured σ̃_kk
    pub stress: f64,
    /// affine stiffness M_k
    pub modulus: f64,
    /// side h_k
    pub side: f64,
    /// solid fraction φ
    pub solid_fraction: f64,
    /// Δt̃
    pub dt: f64,
    /// ε̇̃_max
    pub max_rate: f64,
}

impl ServoAxis {
    /// The rate (compression positive) for this step; updates the integral.
    pub fn rate(&mut self, g: &ServoGains, s: &ServoInput) -> f64 {
        let e = s.target - s.stress;
        if s.modulus <= 0.0 || s.solid_fraction <= 0.0 {
            self.integral = 0.0;
            return if e > 0.0 {
                s.max_rate
            } else if e < 0.0 {
                -s.max_rate
            } else {
                0.0
            };
        }
        let c = crate::math::sqrt64(s.modulus / s.solid_fraction);
        let tau = (g.relaxation * s.side / c).max(20.0 * s.dt);
        let p = e / (s.modulus * tau);
        let unclamped = p + self.integral;
        if unclamped.abs() < s.max_rate {
            self.integral += e * s.dt / (g.integral_ratio * tau * s.modulus * tau);
        }
        (p + self.integral).clamp(-s.max_rate, s.max_rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(target: f64, stress: f64, modulus: f64) -> ServoInput {
        ServoInput { target, stress, modulus, side: 10.0, solid_fraction: 0.6, dt: 0.1, max_rate: 1e-3 }
    }

    #[test]
    fn servo_direction() {
        let g = ServoGains::default();
        // (target, stress, modulus, sign of rate): under-stressed compresses (rate > 0)
        let table =
            [(1e-4, 0.5e-4, 1e-2, 1.0), (1e-4, 2e-4, 1e-2, -1.0), (1e-4, 0.0, 0.0, 1.0), (1e-4, 3e-4, 0.0, -1.0)];
        for (t, s, m, sign) in table {
            let r = ServoAxis::default().rate(&g, &input(t, s, m));
            assert!(r * sign > 0.0, "target {t} stress {s}: rate {r}");
            assert!(r.abs() <= 1e-3);
        }
        assert_eq!(ServoAxis::default().rate(&g, &input(1e-4, 1e-4, 1e-2)), 0.0);
    }

    #[test]
    fn servo_gain_is_dimensionless() {
        // Stiffness and stress scaled by s shorten the wave crossing time by √s. Run the same
        // linear packing (σ = M·ε) both ways, the scaled one with Δt̃/√s: the normalised
        // error histories agree to round-off (each step a few roundings: 1e-12 over 3000).
        let g = ServoGains::default();
        let run = |s: f64| {
            let mut ax = ServoAxis::default();
            let mut inp = input(1e-4 * s, 0.0, 1e-2 * s);
            inp.dt = 0.1 / s.sqrt();
            inp.max_rate = 1e9;
            let mut eps = 0.0;
            let mut hist = [0.0; 3000];
            for h in hist.iter_mut() {
                inp.stress = inp.modulus * eps;
                eps += ax.rate(&g, &inp) * inp.dt;
                *h = (inp.target - inp.modulus * eps) / inp.target;
            }
            hist
        };
        let (a, b) = (run(1.0), run(100.0));
        for (x, y) in a.iter().zip(b.iter()) {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
    }

    #[test]
    fn servo_converges_on_a_linear_packing() {
        // σ = M·ε_c with M equal to the affine stiffness: the error obeys
        // τ²ë + τė + e/4 = 0 (a double root, critical damping) with ė(0) = −e(0)/τ, whose
        // exact solution e/e0 = (1 − t/2τ)·exp(−t/2τ) overshoots by e⁻² = 13.53 % at t = 4τ
        // (the PI zero); the discrete loop (Δt̃/τ ≈ 1e-3) shifts it by O(Δt̃/τ).
        let g = ServoGains::default();
        let mut ax = ServoAxis::default();
        let (m, target) = (1e-2, 1e-4);
        let mut eps = 0.0;
        let mut peak = 0.0f64;
        for _ in 0..200_000 {
            let r = ax.rate(&g, &input(target, m * eps, m));
            eps += r * 0.1;
            peak = peak.max(m * eps);
        }
        assert!(((m * eps - target) / target).abs() < 1e-6);
        let overshoot = peak / target - 1.0;
        assert!((overshoot - (-2.0f64).exp()).abs() < 2e-3, "overshoot {overshoot}, analytic 0.1353");
    }
}
