//! How far the stresses a stage holds depart from their targets while it runs.
//!
//! A stage that holds a stress by the servo (the lateral stress of a drained triaxial stage,
//! the mean stress of constant_p and true_triaxial, the normal stress of a drained simple
//! shear, the components a deformation holds) holds it only as well as the servo follows the
//! loading: at a high rate, or at the reversals of a cyclic stage, it lags. The departure of
//! a held stress σ from its target σ_t is
//!
//! d = |σ − σ_t| / s, s = |σ_t| (or p̃ now, for a target of 0),
//!
//! taken at every step (from the stress of the force pass), from the first step at which
//! every held stress is within [`HELD_WITHIN`] of its target (a stage may start away from
//! it); its largest value is reported per stage, and warned about above [`HELD_DRIFT_WARNING`].

use crate::resolve::{Stage, HELD_COMPONENTS};
use crate::scene::StageKind;
use serde::{Deserialize, Serialize};

/// A held stress counts as reached once within this fraction of its target.
pub const HELD_WITHIN: f64 = 0.02;

/// A stage whose held stresses departed from their targets by more than this fraction is
/// warned about: the test is no longer the one asked for (the drained stage is not drained at
/// constant confinement).
pub const HELD_DRIFT_WARNING: f64 = 0.05;

/// The largest departure of a stage's held stresses so far (checkpointed with the run's
/// drive, so that a resumed run reports the same).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Drift {
    /// every held stress has been within [`HELD_WITHIN`] of its target
    pub reached: bool,
    /// the largest departure d since then
    pub largest: f64,
    /// the global step it was seen at
    pub step: u64,
    /// which held stress (an index into [`held`]'s list)
    pub which: u8,
}

/// A held stress: (scene key, target σ̃, value now).
pub type Held = (&'static str, f64, f64);

/// The stresses `st` holds ([`Held`]), the values from the stress of the force pass (`diag`
/// xx, yy, zz; `shear` yz, xz, xy), in the first slots, the rest `None` (all `None` for a stage
/// that holds none). A fixed array, not a list: it is taken at every step.
pub fn held(st: &Stage, diag: [f64; 3], shear: [f64; 3]) -> [Option<Held>; 6] {
    let p = (diag[0] + diag[1] + diag[2]) / 3.0;
    let mut h = [None; 6];
    match st.kind {
        StageKind::Triaxial => {
            h[0] = Some(("lateral_stress (x)", st.lateral_stress, diag[0]));
            h[1] = Some(("lateral_stress (y)", st.lateral_stress, diag[1]));
        }
        StageKind::ConstantP | StageKind::TrueTriaxial => h[0] = Some(("mean_stress", st.lateral_stress, p)),
        StageKind::SimpleShear if !st.constant_volume => {
            let j = crate::drive::plane(st).1;
            h[0] = Some(("normal_stress", st.lateral_stress, diag[j]));
        }
        StageKind::Deformation => {
            const KEYS: [&str; 6] = ["stress.xx", "stress.yy", "stress.zz", "stress.yz", "stress.xz", "stress.xy"];
            let components = (0..HELD_COMPONENTS.len())
                .filter_map(|k| Some((KEYS[k], st.held[k]?, if k < 3 { diag[k] } else { shear[k - 3] })));
            for (slot, x) in h.iter_mut().zip(components) {
                *slot = Some(x);
            }
        }
        _ => {}
    }
    h
}

impl Drift {
    /// Takes the state after step `step` into account.
    pub fn track(&mut self, st: &Stage, diag: [f64; 3], shear: [f64; 3], step: u64) {
        let h = held(st, diag, shear);
        if h[0].is_none() {
            return;
        }
        let h = h.iter().flatten();
        let p = (diag[0] + diag[1] + diag[2]) / 3.0;
        let d = |&(_, t, v): &(&str, f64, f64)| (v - t).abs() / if t != 0.0 { t.abs() } else { p.abs() };
        if !self.reached {
            self.reached = h.clone().all(|x| d(x) <= HELD_WITHIN);
        }
        if self.reached {
            for (k, x) in h.enumerate() {
                // (a NaN departure, from p = 0 with a zero target, is not one)
                if d(x) > self.largest {
                    *self = Self { reached: true, largest: d(x), step, which: k as u8 };
                }
            }
        }
    }

    /// The stage's report of it: the largest departure, when the stage holds a stress it has
    /// reached.
    pub fn report(&self, st: &Stage) -> Option<f64> {
        (self.reached && held(st, [0.0; 3], [0.0; 3])[0].is_some()).then_some(self.largest)
    }

    /// The warning for stage `number` (from 1), when its held stress departed by more than
    /// [`HELD_DRIFT_WARNING`].
    pub fn warning(&self, st: &Stage, number: usize) -> Option<String> {
        let key = held(st, [0.0; 3], [0.0; 3]).get(self.which as usize).copied().flatten()?.0;
        let rate = st.controlled_rate().map_or("the rate", |r| r.0);
        (self.reached && self.largest > HELD_DRIFT_WARNING).then(|| {
            format!(
                "stage {number} ({}): the held {key} departed from its target by up to {:.1} % (at step {}): the servo does not follow the loading (lower {rate}; the drained test is not at constant confinement there)",
                st.kind.name(),
                100.0 * self.largest,
                self.step
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triaxial() -> Stage {
        Stage { lateral_stress: 1e-4, strain_rate: 1e-5, ..Stage::empty(StageKind::Triaxial, 10) }
    }

    #[test]
    fn a_departure_counts_once_the_target_is_reached_and_the_largest_is_kept() {
        let st = triaxial();
        let mut d = Drift::default();
        // 10 % away at the start: not yet reached, not counted
        d.track(&st, [0.9e-4, 1e-4, 1.2e-4], [0.0; 3], 1);
        assert_eq!(d, Drift::default());
        d.track(&st, [1.01e-4, 0.99e-4, 1.2e-4], [0.0; 3], 2);
        assert!(d.reached && (d.largest - 0.01).abs() < 1e-9 && d.step == 2);
        d.track(&st, [1.0e-4, 0.93e-4, 1.2e-4], [0.0; 3], 3);
        d.track(&st, [1.0e-4, 0.97e-4, 1.2e-4], [0.0; 3], 4);
        assert!((d.largest - 0.07).abs() < 1e-9 && d.step == 3 && d.which == 1, "{d:?}");
        let w = d.warning(&st, 2).unwrap();
        assert!(
            w.starts_with(
                "stage 2 (triaxial): the held lateral_stress (y) departed from its target by up to 7.0 % (at step 3)"
            ),
            "{w}"
        );
        assert!(w.contains("lower strain_rate"), "{w}");
        assert_eq!(d.report(&st), Some(d.largest));
    }

    #[test]
    fn within_the_warning_there_is_none_and_a_stage_holding_nothing_has_no_report() {
        let st = triaxial();
        let mut d = Drift::default();
        d.track(&st, [1.0e-4, 1.01e-4, 1.2e-4], [0.0; 3], 1);
        d.track(&st, [1.0e-4, 1.049e-4, 1.2e-4], [0.0; 3], 1);
        assert!(d.reached && d.warning(&st, 1).is_none());
        let cv = Stage::empty(StageKind::ConstantVolume, 10);
        let mut d = Drift::default();
        d.track(&cv, [1.0, 2.0, 3.0], [0.0; 3], 1);
        assert_eq!((d.report(&cv), d.warning(&cv, 1)), (None, None));
    }

    #[test]
    fn a_deformation_holds_its_components_a_zero_target_against_p() {
        let mut st = Stage::empty(StageKind::Deformation, 10);
        st.held[1] = Some(2e-4);
        st.held[5] = Some(0.0);
        let mut d = Drift::default();
        // p = 2e-4; σ_xy = 1e-5 is 5 % of p
        d.track(&st, [2e-4, 2e-4, 2e-4], [0.0, 0.0, 0.0], 1);
        d.track(&st, [2e-4, 2e-4, 2e-4], [0.0, 0.0, 1.2e-5], 2);
        assert!((d.largest - 0.06).abs() < 1e-9 && d.which == 1, "{d:?}");
        assert!(d.warning(&st, 3).unwrap().contains("held stress.xy"));
    }
}
