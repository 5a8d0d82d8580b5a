//! Every tuner by name, in one table ([`TUNERS`]): what `rovpilot tune
//! --method` accepts, its help, and how each is built from the design
//! settings the command line gathers ([`DesignSettings`]).
//!
//! Adding a tuner is its file in `src/tune/` (a config, a validating
//! constructor, `impl Tuner`) plus one line here; the CLI's `--method` list
//! and its dispatch come from this table.
//!
//! In: a method name and [`DesignSettings`]. Out: a boxed [`Tuner`], or the
//! [`TuneError`] its constructor gives for bad settings.

use super::depth::{design as depth, DepthDesignFn};
use super::tuner::{TuneError, Tuner};
use super::{ga, lqr, mpa, robust_pi, root_locus as rl};

/// The settings a design method may read (each reads its own; the rest
/// keep their defaults). Field names carry their units.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSettings {
    /// Root locus: largest overshoot, percent (equation 22).
    pub overshoot_pct: f64,
    /// Root locus: settling time (equation 23).
    pub settling_s: f64,
    /// Root locus: the natural frequency set directly.
    pub wn_rad_s: Option<f64>,
    /// Root locus: the proportional gains tried.
    pub kp_set: Vec<f64>,
    /// LQR: weight on yaw.
    pub q_yaw: f64,
    /// LQR: weight on yaw rate.
    pub q_rate: f64,
    /// LQR: weight on the input.
    pub r: f64,
    /// Robust: loop phase margin, at least, deg.
    pub pm_min_deg: f64,
    /// Robust: loop gain margin, at least, dB.
    pub gm_min_db: f64,
    /// Robust: the loop's sample rate its margins are taken at, Hz (0: the
    /// continuous loop).
    pub sample_hz: f64,
    /// LQR on the depth loop: weights on depth, its speed and its integral
    /// (the input's is `r`).
    pub depth_q: (f64, f64, f64),
}

impl Default for DesignSettings {
    fn default() -> Self {
        let rl = rl::RootLocusConfig::default();
        let lqr = lqr::LqrConfig::default();
        let rb = robust_pi::RobustConfig::default();
        DesignSettings {
            overshoot_pct: rl.overshoot_pct,
            settling_s: rl.settling_s,
            wn_rad_s: rl.wn_rad_s,
            kp_set: rl.kp_set,
            q_yaw: lqr.q_yaw,
            q_rate: lqr.q_rate,
            r: lqr.r,
            pm_min_deg: rb.pm_min_deg,
            gm_min_db: rb.gm_min_db,
            sample_hz: 1.0 / rb.sample_period_s,
            depth_q: {
                let w = super::mimo::depth_weights();
                (w.q[3], w.q[4], w.q[6])
            },
        }
    }
}

/// One design method.
pub struct Method {
    /// As on the command line (`--method ga`).
    pub name: &'static str,
    /// One line for `--help`.
    pub summary: &'static str,
    pub build: fn(&DesignSettings) -> Result<Box<dyn Tuner>, TuneError>,
    /// The same method on the depth loop (`tune --axis depth`).
    pub depth: DepthDesignFn,
}

/// The design methods, in the paper's order.
pub static TUNERS: &[Method] = &[
    Method {
        name: "root-locus",
        summary: "section 6: poles placed for --overshoot and --settling, kp from --kp-set",
        build: |s| {
            Ok(Box::new(rl::RootLocus::new(rl::RootLocusConfig {
                overshoot_pct: s.overshoot_pct,
                settling_s: s.settling_s,
                wn_rad_s: s.wn_rad_s,
                kp_set: s.kp_set.clone(),
                ..rl::RootLocusConfig::default()
            })?))
        },
        depth: depth::root_locus,
    },
    Method {
        name: "ga",
        summary: "section 8: genetic algorithm, table 4 settings, seeded",
        build: |_| Ok(Box::new(ga::Ga::new(ga::GaConfig::default())?)),
        depth: depth::ga,
    },
    Method {
        name: "mpa",
        summary: "section 10: marine predators algorithm, table 5 settings, seeded",
        build: |_| Ok(Box::new(mpa::Mpa::new(mpa::MpaConfig::default())?)),
        depth: depth::mpa,
    },
    Method {
        name: "lqr",
        summary: "annex A: state feedback from --q-yaw, --q-rate, --r",
        build: |s| {
            Ok(Box::new(lqr::Lqr::new(lqr::LqrConfig {
                q_yaw: s.q_yaw,
                q_rate: s.q_rate,
                r: s.r,
                ..lqr::LqrConfig::default()
            })?))
        },
        depth: depth::lqr,
    },
    Method {
        name: "robust",
        summary: "--pm-deg/--gm-db margins of the loop sampled at --sample-hz (hard), then table 6's step requirements, at inertia 0.5..1.5; log grid + pattern search",
        build: |s| {
            Ok(Box::new(robust_pi::RobustPi::new(robust_pi::RobustConfig {
                pm_min_deg: s.pm_min_deg,
                gm_min_db: s.gm_min_db,
                // 0 Hz: the continuous loop; a negative rate is refused.
                sample_period_s: if s.sample_hz == 0.0 {
                    0.0
                } else {
                    1.0 / s.sample_hz
                },
                ..robust_pi::RobustConfig::default()
            })?))
        },
        depth: depth::robust,
    },
];

/// The method called `name`.
pub fn method(name: &str) -> Option<&'static Method> {
    TUNERS.iter().find(|m| m.name == name)
}

/// Builds the tuner called `name` from `settings`.
pub fn build(name: &str, settings: &DesignSettings) -> Result<Box<dyn Tuner>, TuneError> {
    let m = method(name).ok_or_else(|| TuneError::BadSetting {
        name: "method",
        want: format!(
            "one of {}",
            TUNERS.iter().map(|m| m.name).collect::<Vec<_>>().join(", ")
        ),
        got: format!("{name:?}"),
    })?;
    (m.build)(settings)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_builds_a_tuner_of_its_own_name() {
        let s = DesignSettings::default();
        for m in TUNERS {
            let t = (m.build)(&s).unwrap();
            assert_eq!(t.name(), m.name);
            assert!(std::ptr::eq(method(m.name).unwrap(), m));
        }
        let names: Vec<_> = TUNERS.iter().map(|m| m.name).collect();
        assert_eq!(names, ["root-locus", "ga", "mpa", "lqr", "robust"]);
    }

    #[test]
    fn an_unknown_name_or_a_bad_setting_is_refused() {
        let e = build("pso", &DesignSettings::default()).err().unwrap();
        assert_eq!(
            e.to_string(),
            "method must be one of root-locus, ga, mpa, lqr, robust, got \"pso\""
        );
        let bad = DesignSettings {
            r: -1.0,
            ..DesignSettings::default()
        };
        assert!(build("lqr", &bad).is_err());
    }
}
