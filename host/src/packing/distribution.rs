//! Particle-size distributions, and the one validation of them that both `dimdem run` (the
//! scene's `[particles]` keys) and `dimdem pack` (its flags) use.

use dimdem_core::{Number, MAX_SIZE_RATIO};
use serde::Serialize;

use super::gradation::Gradation;

/// A size distribution of radii (in the units of whoever holds it: the file's, or L0).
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
        /// number fractions (normalised to sum 1)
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
    /// A sieve curve ([`Gradation`]): sizes are diameters, so radii are half of them.
    Gradation(Gradation),
}

/// What is wrong with a distribution, naming the scene key (`dimdem pack` maps it to its flag).
#[derive(Debug, Clone, PartialEq)]
pub struct DistributionError {
    /// the `[particles]` key at fault
    pub key: &'static str,
    /// what is wrong and what is allowed
    pub message: String,
}

/// The keys of a distribution as written (scene keys; `pack` fills them from its flags).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DistributionKeys<'a> {
    /// `distribution`: "uniform" (default), "discrete", "lognormal" or "gradation"
    pub kind: Option<&'a str>,
    /// `radius_min`
    pub radius_min: Option<f64>,
    /// `radius_max`
    pub radius_max: Option<f64>,
    /// `radii`
    pub radii: Option<&'a [f64]>,
    /// `fractions`
    pub fractions: Option<&'a [f64]>,
    /// `radius_median`
    pub radius_median: Option<f64>,
    /// `log_sigma`
    pub log_sigma: Option<f64>,
    /// `sizes` (sieve diameters)
    pub sizes: Option<&'a [f64]>,
    /// `passing` (percent by mass)
    pub passing: Option<&'a [f64]>,
}

fn err<T>(key: &'static str, message: impl Into<String>) -> Result<T, DistributionError> {
    Err(DistributionError { key, message: message.into() })
}

fn positive(key: &'static str, v: Option<f64>) -> Result<Option<f64>, DistributionError> {
    match v {
        Some(x) if !(x.is_finite() && x > 0.0) => err(key, format!("= {}: must be a finite number > 0", Number(x))),
        v => Ok(v),
    }
}

fn required(key: &'static str, v: Option<f64>, kind: &str) -> Result<f64, DistributionError> {
    positive(key, v)?.map_or_else(|| err(key, format!("is required for distribution = \"{kind}\"")), Ok)
}

impl Distribution {
    /// Builds and checks a distribution from its keys: every key the kind does not use is
    /// refused (it would be ignored), radii are finite and > 0, fractions one per radius, and
    /// the size ratio at most [`MAX_SIZE_RATIO`].
    pub fn from_keys(k: &DistributionKeys<'_>) -> Result<Self, DistributionError> {
        let kind = k.kind.unwrap_or("uniform");
        let radius_keys = [
            ("radius_min", k.radius_min.is_some()),
            ("radius_max", k.radius_max.is_some()),
            ("radius_median", k.radius_median.is_some()),
            ("log_sigma", k.log_sigma.is_some()),
        ];
        let sieve_keys = [("sizes", k.sizes.is_some()), ("passing", k.passing.is_some())];
        let discrete_keys = [("radii", k.radii.is_some()), ("fractions", k.fractions.is_some())];
        let unused: Vec<(&'static str, bool)> = match kind {
            "uniform" => [&discrete_keys[..], &radius_keys[2..], &sieve_keys].concat(),
            "discrete" => [&radius_keys[..], &sieve_keys].concat(),
            "lognormal" => [&discrete_keys[..], &sieve_keys].concat(),
            "gradation" => [&radius_keys[..], &discrete_keys].concat(),
            other => {
                return err(
                    "distribution",
                    format!("= \"{other}\": allowed \"uniform\", \"discrete\", \"lognormal\", \"gradation\""),
                )
            }
        };
        if let Some((key, _)) = unused.iter().find(|(_, given)| *given) {
            return err(key, format!("has no meaning with distribution = \"{kind}\""));
        }
        let d = match kind {
            "uniform" => {
                let min = required("radius_min", k.radius_min, kind)?;
                let max = positive("radius_max", k.radius_max)?.unwrap_or(min);
                if max < min {
                    return err("radius_max", format!("= {}: must be >= radius_min = {}", Number(max), Number(min)));
                }
                Self::Uniform { min, max }
            }
            "discrete" => {
                let radii = k.radii.unwrap_or_default().to_vec();
                if radii.is_empty() || radii.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
                    return err("radii", "must be a non-empty list of finite radii > 0");
                }
                let fr = k.fractions.map_or_else(|| vec![1.0; radii.len()], <[f64]>::to_vec);
                if fr.len() != radii.len()
                    || fr.iter().any(|f| !(f.is_finite() && *f >= 0.0))
                    || fr.iter().sum::<f64>() <= 0.0
                {
                    return err("fractions", "must list one number fraction >= 0 per radius, not all 0");
                }
                let s: f64 = fr.iter().sum();
                Self::Discrete { radii, fractions: fr.iter().map(|f| f / s).collect() }
            }
            "gradation" => {
                let sizes = k.sizes.ok_or(DistributionError {
                    key: "sizes",
                    message: "is required for distribution = \"gradation\" (sieve sizes, increasing)".into(),
                })?;
                let passing = k.passing.ok_or(DistributionError {
                    key: "passing",
                    message: "is required for distribution = \"gradation\" (percent passing by mass)".into(),
                })?;
                Self::Gradation(
                    Gradation::new(sizes, passing).map_err(|(key, message)| DistributionError { key, message })?,
                )
            }
            _ => {
                let median = required("radius_median", k.radius_median, kind)?;
                let log_sigma = required("log_sigma", k.log_sigma, kind)?;
                let min = required("radius_min", k.radius_min, kind)?;
                let max = required("radius_max", k.radius_max, kind)?;
                if !(min <= median && median <= max) {
                    return err("radius_median", "must lie within [radius_min, radius_max]");
                }
                Self::Lognormal { median, log_sigma, min, max }
            }
        };
        let ratio = d.r_max() / d.r_min();
        if ratio > MAX_SIZE_RATIO {
            let key = match d {
                Self::Discrete { .. } => "radii",
                Self::Gradation(_) => "sizes",
                _ => "radius_max",
            };
            return err(key, format!("gives a size ratio R_max/R_min = {}: at most {MAX_SIZE_RATIO}", Number(ratio)));
        }
        Ok(d)
    }

    /// Smallest radius the distribution can produce.
    pub fn r_min(&self) -> f64 {
        match self {
            Self::Uniform { min, .. } | Self::Lognormal { min, .. } => *min,
            Self::Discrete { radii, .. } => radii.iter().copied().fold(f64::INFINITY, f64::min),
            Self::Gradation(g) => g.d_min() / 2.0,
        }
    }

    /// Largest radius the distribution can produce.
    pub fn r_max(&self) -> f64 {
        match self {
            Self::Uniform { max, .. } | Self::Lognormal { max, .. } => *max,
            Self::Discrete { radii, .. } => radii.iter().copied().fold(0.0, f64::max),
            Self::Gradation(g) => g.d_max() / 2.0,
        }
    }

    /// For a gradation whose `count` spheres leave its coarse end under-represented
    /// ([`Gradation::coarse_end_shortfall`]), the warning that says so and how many would do.
    pub fn coarse_end_warning(&self, count: usize) -> Option<String> {
        let Self::Gradation(g) = self else { return None };
        g.coarse_end_shortfall(count).map(|(d90, expected, need)| {
            format!(
                "count = {count} gives on average {:.1} spheres coarser than D90 = {} (the coarsest tenth of the mass): at least {need} spheres would give it {}",
                expected,
                super::gradation::sig4(d90),
                super::COARSE_END_SPHERES
            )
        })
    }

    /// Every radius times `s` (fractions and the spread of ln r unchanged).
    pub fn scaled(&self, s: f64) -> Self {
        match self {
            Self::Uniform { min, max } => Self::Uniform { min: min * s, max: max * s },
            Self::Discrete { radii, fractions } => {
                Self::Discrete { radii: radii.iter().map(|r| r * s).collect(), fractions: fractions.clone() }
            }
            Self::Lognormal { median, log_sigma, min, max } => {
                Self::Lognormal { median: median * s, log_sigma: *log_sigma, min: min * s, max: max * s }
            }
            Self::Gradation(g) => Self::Gradation(g.scaled(s)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_takes_its_keys_and_refuses_the_others() {
        let radii = [0.5, 12.5];
        let two = [0.5, 1.0];
        // (keys, Ok(r_min, r_max) or Err(key, fragment))
        type Case<'a> = (DistributionKeys<'a>, Result<(f64, f64), (&'static str, &'static str)>);
        let cases: Vec<Case> = vec![
            (DistributionKeys { radius_min: Some(0.5), ..Default::default() }, Ok((0.5, 0.5))),
            (DistributionKeys { radius_min: Some(0.5), radius_max: Some(0.75), ..Default::default() }, Ok((0.5, 0.75))),
            (DistributionKeys { radius_max: Some(0.75), ..Default::default() }, Err(("radius_min", "is required"))),
            (
                DistributionKeys { radius_min: Some(0.5), radius_max: Some(0.4), ..Default::default() },
                Err(("radius_max", "must be >= radius_min")),
            ),
            (
                DistributionKeys { radius_min: Some(0.5), radii: Some(&two), ..Default::default() },
                Err(("radii", "has no meaning with distribution = \"uniform\"")),
            ),
            (DistributionKeys { kind: Some("discrete"), radii: Some(&two), ..Default::default() }, Ok((0.5, 1.0))),
            (
                DistributionKeys { kind: Some("discrete"), radii: Some(&radii), ..Default::default() },
                Err(("radii", "size ratio R_max/R_min = 25")),
            ),
            (
                DistributionKeys {
                    kind: Some("discrete"),
                    radii: Some(&two),
                    radius_min: Some(0.5),
                    ..Default::default()
                },
                Err(("radius_min", "has no meaning")),
            ),
            (
                DistributionKeys {
                    kind: Some("discrete"),
                    radii: Some(&two),
                    fractions: Some(&[1.0]),
                    ..Default::default()
                },
                Err(("fractions", "one number fraction")),
            ),
            (
                DistributionKeys { radius_min: Some(0.5), radius_max: Some(10.5), ..Default::default() },
                Err(("radius_max", "size ratio R_max/R_min = 21")),
            ),
            (
                DistributionKeys {
                    kind: Some("lognormal"),
                    radius_median: Some(0.6),
                    log_sigma: Some(0.1),
                    radius_min: Some(0.5),
                    radius_max: Some(0.9),
                    ..Default::default()
                },
                Ok((0.5, 0.9)),
            ),
            (
                DistributionKeys { kind: Some("lognormal"), radius_min: Some(0.5), ..Default::default() },
                Err(("radius_median", "is required")),
            ),
            (DistributionKeys { kind: Some("gamma"), ..Default::default() }, Err(("distribution", "allowed"))),
            (
                DistributionKeys { radius_min: Some(f64::NAN), ..Default::default() },
                Err(("radius_min", "= NaN: must be a finite number > 0")),
            ),
        ];
        for (keys, want) in cases {
            match (Distribution::from_keys(&keys), want) {
                (Ok(d), Ok((lo, hi))) => assert_eq!((d.r_min(), d.r_max()), (lo, hi), "{keys:?}"),
                (Err(e), Err((key, frag))) => {
                    assert_eq!(e.key, key, "{keys:?}: {e:?}");
                    assert!(e.message.contains(frag), "{keys:?}: {:?} lacks {frag:?}", e.message);
                }
                (got, want) => panic!("{keys:?}: {got:?}, expected {want:?}"),
            }
        }
    }

    #[test]
    fn discrete_fractions_are_normalised() {
        let d = Distribution::from_keys(&DistributionKeys {
            kind: Some("discrete"),
            radii: Some(&[0.5, 1.0]),
            fractions: Some(&[1.0, 3.0]),
            ..Default::default()
        })
        .unwrap();
        assert_eq!(d, Distribution::Discrete { radii: vec![0.5, 1.0], fractions: vec![0.25, 0.75] });
    }
}
