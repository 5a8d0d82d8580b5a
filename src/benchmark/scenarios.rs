//! The benchmark's scenarios, built in code (pure): one per figure group,
//! each the same for every controller but for the controller's parameters.
//!
//! In: the settings, a plant case, a controller. Out: a [`Scenario`] for
//! the runner.

use super::{Controller, Settings};
use crate::model::plants::{Model, PlantSpec};
use crate::scenario::{Action, Scenario};

/// The tether's torsion spring on every case, PWM per rad.
pub const TETHER_PWM_PER_RAD: f64 = 20.0;
/// The thrusters' dead zone on every case, PWM.
pub const DEAD_ZONE_PWM: f64 = 10.0;
/// Station keeping is measured from this time on (after the mode change), s.
pub const STATION_FROM_S: f64 = 5.0;
/// Drift is measured from this time on, s.
pub const DRIFT_FROM_S: f64 = 10.0;
/// The yaw stick's burst for the bounce-back: full stick from, to, s.
pub const BOUNCE_STICK_S: (f64, f64) = (2.0, 5.0);
/// A step is commanded at this time, s.
pub const STEP_AT_S: f64 = 2.0;

/// One figure group's scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Case {
    /// Station keeping under tether torque steps and a drifting torque.
    Station,
    /// A 30 deg heading step (GUIDED).
    Step30,
    /// A 90 deg heading step (GUIDED).
    Step90,
    /// Full-rate yaw held 3 s on the stick, released (STABILIZE).
    Bounce,
    /// Heading hold with a 1 deg/s gyro bias appearing at 10 s (STABILIZE).
    Drift,
}

impl Case {
    pub const ALL: [Case; 5] = [
        Case::Station,
        Case::Step30,
        Case::Step90,
        Case::Bounce,
        Case::Drift,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Case::Station => "station",
            Case::Step30 => "step30",
            Case::Step90 => "step90",
            Case::Bounce => "bounce",
            Case::Drift => "drift",
        }
    }

    /// The scenario of this case for `c` on `model` at `inertia`.
    pub fn scenario(self, set: &Settings, model: Model, inertia: f64, c: &Controller) -> Scenario {
        let mut tl: Vec<(f64, Action)> = Vec::new();
        let (mode, duration_s) = match self {
            Case::Station => {
                station_disturbance(set.station_s, &mut tl);
                (0, set.station_s)
            }
            Case::Step30 | Case::Step90 => {
                let deg: f64 = if self == Case::Step30 { 30.0 } else { 90.0 };
                tl.push((STEP_AT_S, Action::Step(deg.to_radians())));
                (4, if self == Case::Step30 { 22.0 } else { 32.0 })
            }
            Case::Bounce => {
                tl.push((BOUNCE_STICK_S.0, Action::Stick(1.0)));
                tl.push((BOUNCE_STICK_S.1, Action::Stick(0.0)));
                (0, BOUNCE_STICK_S.1 + 10.0)
            }
            Case::Drift => {
                // The bias appears once the heading is held (issue 34): what
                // the estimator does with a bias it did not start with.
                tl.push((DRIFT_FROM_S, Action::GyroBias(1.0)));
                (0, set.drift_s)
            }
        };
        tl.insert(0, (0.0, Action::Mode(mode)));
        Scenario {
            plant: PlantSpec {
                model: model.clone(),
                inertia_scale: inertia,
                tether_pwm_per_rad: TETHER_PWM_PER_RAD,
                dead_zone_pwm: DEAD_ZONE_PWM,
                ..PlantSpec::default()
            },
            seed: set.seed,
            kp: c.kp,
            ki: c.ki,
            duration_s,
            initial_heading_deg: 0.0,
            timeline: tl,
            checks: Vec::new(),
            sensor_noise: true,
            magnetometer: true,
            sensor: crate::sitl::board::SensorOutput::Imu,
            no_failsafe: false,
            params: c.params.clone(),
            gyro_bias_deg_s: 0.0,
        }
    }
}

/// The disturbance profile, as torque in PWM: steps of the tether's pull
/// (+30 at 10 s, -20 at 40 s), then a drift from -20 to +40 over 30 s in
/// 0.5 s stairs, then released to 0 at 3/4 of the run; scaled in time to
/// `duration_s` (the profile is laid out on 120 s).
fn station_disturbance(duration_s: f64, tl: &mut Vec<(f64, Action)>) {
    let k = duration_s / 120.0;
    tl.push((10.0 * k, Action::Disturbance(30.0)));
    tl.push((40.0 * k, Action::Disturbance(-20.0)));
    let stairs = 60;
    for i in 0..=stairs {
        let f = i as f64 / stairs as f64;
        tl.push(((60.0 + 30.0 * f) * k, Action::Disturbance(-20.0 + 60.0 * f)));
    }
    tl.push((100.0 * k, Action::Disturbance(0.0)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_is_the_same_but_for_the_controller() {
        let set = Settings::full(std::env::temp_dir());
        let a = Controller {
            name: "a".into(),
            kp: 260.0,
            ki: 70.0,
            params: vec![],
        };
        let b = Controller {
            name: "b".into(),
            kp: 260.0,
            ki: 70.0,
            params: vec![("YAW_CTRL".into(), 1.0)],
        };
        for case in Case::ALL {
            let (sa, sb) = (
                case.scenario(&set, Model::Tf, 1.0, &a),
                case.scenario(&set, Model::Tf, 1.0, &b),
            );
            assert_eq!(sa.timeline, sb.timeline);
            assert_eq!(sa.plant, sb.plant);
            assert_ne!(sa.params, sb.params);
        }
        let s = Case::Station.scenario(&set, Model::Tf, 1.0, &a);
        assert!(s.timeline.windows(2).all(|w| w[0].0 <= w[1].0));
        assert_eq!(s.timeline.last().unwrap().1, Action::Disturbance(0.0));
        assert!(Case::Drift
            .scenario(&set, Model::Tf, 1.0, &a)
            .timeline
            .contains(&(DRIFT_FROM_S, Action::GyroBias(1.0))));
    }
}
