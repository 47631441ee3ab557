//! The periodic orthorhombic cell (docs/PHYSICS.md §5), kept in `f64` whatever the precision.
//!
//! Sides h_k evolve under a diagonal velocity gradient D = diag(−ε̇̃_k) (ε̇̃ compression
//! positive) exactly in log strain: h_k(n+1) = h_k(n)·exp(−ε̇̃_k·Δt̃). Reported strains are
//! log strains, compression positive: ε_k = −ln(h_k/h_k,0), ε_a = ε_3, ε_v = −ln(V/V_0).

use crate::ConfigError;

/// The largest log strain one step may apply on an axis (1 %): beyond it the step is refused
/// as a configuration error (no DEM scene needs it; it keeps every contact update bounded).
pub const MAX_STRAIN_PER_STEP: f64 = 0.01;

/// The largest cell side accepted (L0): 1e15 diameters keeps the volume finite in `f64`.
pub const MAX_CELL_SIDE: f64 = 1e15;

/// Cell state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// current sides (L0)
    pub h: [f64; 3],
    /// sides at the strain reference (L0)
    pub h0: [f64; 3],
}

impl Cell {
    /// A cell of sides `h` (L0), each finite and > 0; the strain reference is `h`.
    pub fn new(h: [f64; 3]) -> Result<Self, ConfigError> {
        for v in h {
            if !v.is_finite() {
                return Err(ConfigError::NonFinite("cell"));
            }
            if v <= 0.0 {
                return Err(ConfigError::NonPositive("cell"));
            }
            if v > MAX_CELL_SIDE {
                return Err(ConfigError::OutOfRange { name: "cell", value: v, min: 0.0, max: MAX_CELL_SIDE });
            }
        }
        Ok(Self { h, h0: h })
    }
    /// V = h_1·h_2·h_3
    pub fn volume(&self) -> f64 {
        self.h[0] * self.h[1] * self.h[2]
    }
    /// Log strains ε_k = −ln(h_k/h_k,0), compression positive.
    pub fn strain(&self) -> [f64; 3] {
        let mut e = [0.0; 3];
        for (k, ek) in e.iter_mut().enumerate() {
            // + 0.0 turns −0 (from −ln 1) into +0
            *ek = -crate::math::ln(self.h[k] / self.h0[k]) + 0.0;
        }
        e
    }
    /// Volumetric strain ε_v = −ln(V/V_0), compression positive.
    pub fn volumetric_strain(&self) -> f64 {
        -crate::math::ln(self.volume() / (self.h0[0] * self.h0[1] * self.h0[2])) + 0.0
    }
    /// Sides after one step at `rates` (compression positive) and step `dt`.
    pub fn advanced(&self, rates: [f64; 3], dt: f64) -> [f64; 3] {
        let mut h = self.h;
        for k in 0..3 {
            h[k] *= crate::math::exp(-rates[k] * dt);
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_strain_is_exact_and_compression_positive() {
        let mut c = Cell::new([10.0, 10.0, 10.0]).unwrap();
        // 1000 steps at 1e-3 per T0 with dt = 0.5 on z: ε_a = 0.5 (each step's exp is correctly
        // rounded to 1 ulp; 1000 roundings: ≤ 1000·ε relative in h)
        for _ in 0..1000 {
            c.h = c.advanced([0.0, 0.0, 1e-3], 0.5);
        }
        let e = c.strain();
        assert!((e[2] - 0.5).abs() < 2e3 * f64::EPSILON);
        assert!(e[0] == 0.0 && e[1] == 0.0);
        assert!((c.volumetric_strain() - 0.5).abs() < 2e3 * f64::EPSILON);
        assert!(c.h[2] < 10.0);
    }

    #[test]
    fn constant_volume_keeps_volume() {
        let mut c = Cell::new([8.0, 9.0, 10.0]).unwrap();
        let ctl = crate::CellControl::constant_volume(1e-3);
        let rates = ctl.axes.map(|a| match a {
            crate::AxisControl::Rate(r) => r,
            _ => unreachable!(),
        });
        for _ in 0..1000 {
            c.h = c.advanced(rates, 0.5);
        }
        assert!(c.volumetric_strain().abs() < 1e4 * f64::EPSILON);
        assert!((c.strain()[2] - 0.5).abs() < 2e3 * f64::EPSILON);
    }

    #[test]
    fn rejects_bad_sides() {
        assert_eq!(Cell::new([1.0, 0.0, 1.0]), Err(ConfigError::NonPositive("cell")));
        assert_eq!(Cell::new([1.0, f64::INFINITY, 1.0]), Err(ConfigError::NonFinite("cell")));
    }
}
