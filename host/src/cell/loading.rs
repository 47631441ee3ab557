//! What a cell is asked to do in one call: a velocity gradient, the stress components held by
//! the servo meanwhile, and for how long; checked before any step.

use dimdem_core::{CellControl, Mat3, Number, MAX_STRAIN_PER_STEP};

use crate::error::InputError;
use crate::resolve::{default_servo_max_rate, HELD_COMPONENTS};

/// The names of the stress components, in the order of [`HELD_COMPONENTS`] (Voigt: xx, yy,
/// zz, yz, xz, xy).
pub const COMPONENT_NAMES: [&str; 6] = ["xx", "yy", "zz", "yz", "xz", "xy"];

/// How long a deformation lasts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Until {
    /// this many steps
    Steps(u64),
    /// until t̃ has advanced by this much (T0): the steps that reach it
    Duration(f64),
}

/// One deformation of a cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Loading {
    /// the velocity gradient L (1/T0; extension positive, v = L·x), as a deformation stage's
    /// `velocity_gradient`; the rows of a component held by the servo are ignored there
    pub velocity_gradient: Mat3,
    /// stress components held by the servo meanwhile: (index in [`COMPONENT_NAMES`], σ̃ in
    /// units of E, compression positive as in the history)
    pub held: Vec<(usize, f64)>,
    /// how long
    pub until: Until,
    /// the servo's largest rate (1/T0); default ten times the largest rate of L, at least
    /// 1e-3, at most the kernel's limit ([`default_servo_max_rate`])
    pub servo_max_rate: Option<f64>,
}

fn bad(key: &str, msg: impl std::fmt::Display) -> InputError {
    InputError::at("cell", None, Some(format!("`{key}`")), msg)
}

impl Loading {
    /// The kernel's control of this loading at step Δt̃ `dt`, or the first bad value, named.
    pub fn control(&self, dt: f64) -> Result<CellControl, InputError> {
        let limit = MAX_STRAIN_PER_STEP / dt;
        let mut largest = 0.0f64;
        for (i, row) in self.velocity_gradient.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                if !v.is_finite() || v.abs() > limit {
                    let msg = format!(
                        "[{i}][{j}] = {}: must be finite with |L_ij| <= {} per T0 (the kernel moves the cell by at most {MAX_STRAIN_PER_STEP} per step at dt = {})",
                        Number(v),
                        Number(limit),
                        Number(dt)
                    );
                    return Err(bad("velocity_gradient", msg));
                }
                largest = largest.max(v.abs());
            }
        }
        let mut held = Vec::with_capacity(self.held.len());
        for &(k, s) in &self.held {
            let Some(&(i, j)) = HELD_COMPONENTS.get(k) else {
                return Err(bad("stress", format!("component {k}: allowed 0-5 (xx, yy, zz, yz, xz, xy)")));
            };
            let name = COMPONENT_NAMES[k];
            if !s.is_finite() || (i == j && s <= 0.0) {
                let what = if i == j {
                    "a compressive normal stress > 0 (cohesionless spheres take no tension)"
                } else {
                    "finite"
                };
                return Err(bad(&format!("stress.{name}"), format!("= {}: must be {what}", Number(s))));
            }
            held.push((i, j, s));
        }
        let max_rate = match self.servo_max_rate {
            Some(r) if !(r.is_finite() && r > 0.0 && r <= limit) => {
                return Err(bad("servo_max_rate", format!("= {}: allowed 0 < rate <= {}", Number(r), Number(limit))))
            }
            Some(r) => r,
            None => default_servo_max_rate(largest, dt),
        };
        Ok(CellControl::from_velocity_gradient(&self.velocity_gradient, &held, max_rate))
    }

    /// The steps this loading takes from t̃ `time` at Δt̃ `dt` when that is known beforehand
    /// (a fixed step), and the duration's end.
    pub fn checked_until(&self) -> Result<Until, InputError> {
        match self.until {
            Until::Steps(n) => Ok(Until::Steps(n)),
            Until::Duration(d) if d.is_finite() && d >= 0.0 => Ok(Until::Duration(d)),
            Until::Duration(d) => Err(bad("duration", format!("= {}: must be finite and >= 0", Number(d)))),
        }
    }
}
