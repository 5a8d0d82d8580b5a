//! Scenario files: a SITL run described as text (pure parsing and checking).
//!
//! In: the file's text. Out: a [`Scenario`] (plant, seed, gains, a timeline
//! of events, pass/fail criteria), or an error naming the file and line.
//! [`run`] plays a scenario through the whole daemon, over one of the links
//! of [`board_link`] (in-process by default, or `wire`: a pty or a Unix
//! socket); [`report`] turns the recorded run into step figures and verdicts.
//!
//! Format: one directive per line, `#` starts a comment.
//!
//! ```text
//! plant tf                 # first-principles | tf | armax | tf:NUM/DEN
//! seed 3
//! gains 260 70             # YAW_KP YAW_KI
//! param YAW_CTRL 1         # any vehicle parameter, set before the run
//! gyro_bias 1              # constant bias of the board's gyro, deg/s
//! duration 20              # simulated seconds
//! initial_heading 0        # degrees
//! inertia_scale 1.0        # also: tether PWM/RAD, dead_zone PWM, noise RAD, thruster_lag on|off
//! sensor_noise on          # off: an ideal IMU
//! magnetometer on          # off: gyro-only heading, as the paper's board
//! board_sends imu          # attitude: the board sends ATTITUDE, not SCALED_IMU
//! at 1 mode GUIDED         # any mode of the vehicle's registry, by name
//! at 2 step 0.5            # heading step, rad, from the current target (CONDITION_YAW, rate 0)
//! at 12 disturbance 40     # constant disturbance torque from now on, as PWM
//! at 15 stick 0.3          # yaw stick position, -1..1 (MANUAL_CONTROL r)
//! at 20 gyro_bias 1        # the gyro's z bias from now on, deg/s (SIM_GYR1_BIAS_Z)
//! at 25 throttle -1        # throttle stick, -1..1, positive up (MANUAL_CONTROL z)
//! at 30 forward 1          # forward stick, -1..1, positive ahead (MANUAL_CONTROL x)
//! at 40 buoyancy 1.2       # net buoyancy from now on, N (SIM_BUOYANCY)
//! check overshoot_pct < 25 # a criterion on every step's figures (any field of analyze --json)
//! check heading_rms_deg < 3 from 10 to 60   # over a window (s; default: the whole run)
//! check bounce_back_deg < 2                 # on every stick release in the window
//! check depth_error_m < 0.05 from 30 to 60   # reported depth against the truth
//! check depth_hold_m < 0.05 from 35 to 60    # true depth's largest change in the window
//! check no_failsafe        # fails if any failsafe trips during the run
//! ```
//!
//! A criterion is on each step commanded in its window (the step figures),
//! on the window as a whole (heading error RMS, 95th percentile and largest,
//! drift, effort RMS and total variation, time in saturation) or on each
//! stick release in it (bounce-back, settling): [`criteria`]. A criterion
//! that finds nothing to measure (no step, no release, no sample in its
//! window) fails, saying so.

pub mod board_link;
pub mod criteria;
pub mod report;
pub mod run;
mod wire;

use std::path::Path;

use crate::model::plants::{Model, PlantSpec};
use crate::sitl::board::SensorOutput;

/// Why a scenario file was refused.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{path}: {err}")]
    Io { path: String, err: std::io::Error },
    #[error("{path}:{line}: {what}")]
    Line {
        path: String,
        line: usize,
        what: String,
    },
}

/// Something the timeline does at a simulated time.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Enter a mode (ArduSub number).
    Mode(u32),
    /// Move the heading target by this many rad, at once.
    Step(f64),
    /// Set the constant disturbance, PWM.
    Disturbance(f64),
    /// Set the yaw stick, -1..1.
    Stick(f64),
    /// Set the board's gyro bias on z from now on, deg/s (SIM_GYR1_BIAS_Z):
    /// a bias that appears while running.
    GyroBias(f64),
    /// The throttle stick, -1..1, positive up (MANUAL_CONTROL z).
    Throttle(f64),
    /// The forward stick, -1..1, positive ahead (MANUAL_CONTROL x: surge).
    Forward(f64),
    /// The vehicle's net buoyancy from now on, N (SIM_BUOYANCY).
    Buoyancy(f64),
}

/// A pass/fail criterion.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// A step figure (`overshoot_pct`, `ts2_s`, ...), a window figure or a
    /// release figure ([`criteria`]).
    pub metric: String,
    /// True for `<`, false for `>`.
    pub below: bool,
    pub limit: f64,
    /// The window the criterion applies to, s since the run's start.
    pub from_s: f64,
    pub to_s: f64,
}

impl Check {
    /// As the file writes it (`heading_rms_deg < 3 from 10 to 60`).
    pub fn describe(&self) -> String {
        let mut s = format!(
            "{} {} {}",
            self.metric,
            if self.below { "<" } else { ">" },
            self.limit
        );
        if self.from_s > 0.0 {
            s += &format!(" from {}", self.from_s);
        }
        if self.to_s.is_finite() {
            s += &format!(" to {}", self.to_s);
        }
        s
    }

    /// Whether `v` passes.
    pub fn passes(&self, v: f64) -> bool {
        if self.below {
            v < self.limit
        } else {
            v > self.limit
        }
    }
}

/// A whole scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub plant: PlantSpec,
    pub seed: u64,
    pub kp: f32,
    pub ki: f32,
    pub duration_s: f64,
    pub initial_heading_deg: f64,
    /// Events sorted by time.
    pub timeline: Vec<(f64, Action)>,
    pub checks: Vec<Check>,
    /// Whether the simulated IMU adds its noise (off: an ideal sensor).
    pub sensor_noise: bool,
    /// Whether the simulated IMU has a magnetometer (off: gyro-only heading,
    /// as the paper's board).
    pub magnetometer: bool,
    /// What the simulated board sends.
    pub sensor: SensorOutput,
    /// `check no_failsafe`: the run fails if any failsafe trips.
    pub no_failsafe: bool,
    /// Vehicle parameters set before the run (after `gains`), by name.
    pub params: Vec<(String, f32)>,
    /// Constant bias of the board's gyro, deg/s (every axis).
    pub gyro_bias_deg_s: f64,
}

/// The step figures a check may use (the rest: [`criteria`]).
pub const STEP_METRICS: &[&str] = &[
    "tp_s",
    "ts2_s",
    "ts5_s",
    "overshoot_pct",
    "rise_s",
    "ss_error",
    "peak_effort_pwm",
    "itae",
    "ise",
    "iae",
];

fn mode_number(name: &str) -> Option<u32> {
    crate::vehicle::modes::Mode::from_name(name).map(|m| m.number())
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.display().to_string(),
            err: e,
        })?;
        Scenario::parse(&text, &path.display().to_string())
    }

    pub fn parse(text: &str, path: &str) -> Result<Scenario, ScenarioError> {
        let mut s = Scenario {
            plant: PlantSpec::default(),
            seed: 1,
            kp: 260.0,
            ki: 70.0,
            duration_s: 20.0,
            initial_heading_deg: 0.0,
            timeline: Vec::new(),
            checks: Vec::new(),
            sensor_noise: true,
            magnetometer: true,
            sensor: SensorOutput::Imu,
            no_failsafe: false,
            params: Vec::new(),
            gyro_bias_deg_s: 0.0,
        };
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let err = |what: String| ScenarioError::Line {
                path: path.to_string(),
                line: i + 1,
                what,
            };
            let w: Vec<&str> = line.split_whitespace().collect();
            let num = |k: usize| -> Result<f64, ScenarioError> {
                let t = w
                    .get(k)
                    .ok_or_else(|| err(format!("`{line}`: missing a number")))?;
                t.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(format!("`{t}` is not a finite number")))
            };
            let arity = |n: usize| -> Result<(), ScenarioError> {
                if w.len() == n {
                    Ok(())
                } else {
                    Err(err(format!("`{line}`: expected {} word(s)", n)))
                }
            };
            match w[0] {
                "plant" => {
                    arity(2)?;
                    s.plant.model = w[1].parse::<Model>().map_err(err)?;
                }
                "seed" => {
                    arity(2)?;
                    s.seed = w[1]
                        .parse()
                        .map_err(|_| err(format!("`{}` is not a seed", w[1])))?;
                }
                "gains" => {
                    arity(3)?;
                    s.kp = num(1)? as f32;
                    s.ki = num(2)? as f32;
                    if s.kp < 0.0 || s.ki < 0.0 || s.kp > 2000.0 || s.ki > 2000.0 {
                        return Err(err(
                            "gains must be within 0..2000 (YAW_KP/YAW_KI ranges)".into()
                        ));
                    }
                }
                "param" => {
                    arity(3)?;
                    let v = num(2)? as f32;
                    crate::params::ParamStore::default()
                        .set(w[1], v)
                        .map_err(|e| err(format!("param: {e}")))?;
                    s.params.push((w[1].to_string(), v));
                }
                "gyro_bias" => {
                    arity(2)?;
                    s.gyro_bias_deg_s = num(1)?;
                    if s.gyro_bias_deg_s.abs() > 100.0 {
                        return Err(err("gyro_bias must be within -100..100 deg/s".into()));
                    }
                }
                "duration" => {
                    arity(2)?;
                    s.duration_s = num(1)?;
                    if !(0.0..=86_400.0).contains(&s.duration_s) || s.duration_s == 0.0 {
                        return Err(err("duration must be within 0..86400 s".into()));
                    }
                }
                "initial_heading" => {
                    arity(2)?;
                    s.initial_heading_deg = num(1)?;
                }
                "inertia_scale" | "tether" | "dead_zone" | "noise" => {
                    arity(2)?;
                    let v = num(1)?;
                    match w[0] {
                        "inertia_scale" => s.plant.inertia_scale = v,
                        "tether" => s.plant.tether_pwm_per_rad = v,
                        "dead_zone" => s.plant.dead_zone_pwm = v,
                        _ => s.plant.noise_sd_rad = v,
                    }
                }
                "sensor_noise" | "magnetometer" => {
                    arity(2)?;
                    let v = match w[1] {
                        "on" => true,
                        "off" => false,
                        o => return Err(err(format!("{} `{o}`: expected on or off", w[0]))),
                    };
                    if w[0] == "sensor_noise" {
                        s.sensor_noise = v;
                    } else {
                        s.magnetometer = v;
                    }
                }
                "board_sends" => {
                    arity(2)?;
                    s.sensor = w[1].parse().map_err(|e| err(format!("board_sends {e}")))?;
                }
                "thruster_lag" => {
                    arity(2)?;
                    s.plant.thruster_lag = Some(match w[1] {
                        "on" => true,
                        "off" => false,
                        o => return Err(err(format!("thruster_lag `{o}`: expected on or off"))),
                    });
                }
                "at" => {
                    if w.len() != 4 {
                        return Err(err(format!("`{line}`: expected `at TIME ACTION VALUE`")));
                    }
                    // The action's value, refused beyond +-limit.
                    let bounded = |limit: f64, why: &str| -> Result<f64, ScenarioError> {
                        let v = num(3)?;
                        if v.abs() > limit {
                            return Err(err(why.into()));
                        }
                        Ok(v)
                    };
                    let t = num(1)?;
                    if t < 0.0 {
                        return Err(err("times must be >= 0".into()));
                    }
                    let a = match w[2] {
                        "mode" => Action::Mode(mode_number(w[3]).ok_or_else(|| {
                            err(format!(
                                "mode `{}`: rovpilot flies {}",
                                w[3],
                                crate::vehicle::modes::names(", ")
                            ))
                        })?),
                        "step" => Action::Step(num(3)?),
                        "disturbance" => Action::Disturbance(num(3)?.clamp(-400.0, 400.0)),
                        "stick" => Action::Stick(bounded(1.0, "stick positions are within -1..1")?),
                        "gyro_bias" => Action::GyroBias(bounded(
                            50.0,
                            "gyro_bias must be within -50..50 deg/s",
                        )?),
                        "throttle" => Action::Throttle(bounded(
                            1.0,
                            "throttle positions are within -1..1",
                        )?),
                        "forward" => Action::Forward(bounded(
                            1.0,
                            "forward positions are within -1..1",
                        )?),
                        "buoyancy" => {
                            Action::Buoyancy(bounded(20.0, "buoyancy must be within -20..20 N")?)
                        }
                        o => {
                            return Err(err(format!(
                                "unknown action `{o}`: mode, step, disturbance, stick, throttle, forward, buoyancy or gyro_bias"
                            )))
                        }
                    };
                    s.timeline.push((t, a));
                }
                "check" if w.get(1) == Some(&"no_failsafe") => {
                    arity(2)?;
                    s.no_failsafe = true;
                }
                "check" => {
                    if !matches!(w.len(), 4 | 6 | 8) {
                        return Err(err(format!(
                            "`{line}`: expected `check METRIC < LIMIT [from S] [to S]`"
                        )));
                    }
                    if criteria::kind(w[1]).is_none() {
                        let all: Vec<&str> = STEP_METRICS
                            .iter()
                            .chain(criteria::WINDOW_METRICS)
                            .chain(criteria::RELEASE_METRICS)
                            .copied()
                            .collect();
                        return Err(err(format!(
                            "unknown metric `{}`; one of {}",
                            w[1],
                            all.join(", ")
                        )));
                    }
                    let (mut from_s, mut to_s) = (0.0, f64::INFINITY);
                    for k in (4..w.len()).step_by(2) {
                        match w[k] {
                            "from" => from_s = num(k + 1)?,
                            "to" => to_s = num(k + 1)?,
                            o => return Err(err(format!("`{o}`: expected from or to"))),
                        }
                    }
                    if from_s < 0.0 || to_s <= from_s {
                        return Err(err(format!(
                            "window {from_s}..{to_s} s: needs 0 <= from < to"
                        )));
                    }
                    let below = match w[2] {
                        "<" => true,
                        ">" => false,
                        o => return Err(err(format!("`{o}`: expected < or >"))),
                    };
                    s.checks.push(Check {
                        metric: w[1].to_string(),
                        below,
                        limit: num(3)?,
                        from_s,
                        to_s,
                    });
                }
                other => return Err(err(format!("unknown directive `{other}`"))),
            }
        }
        s.plant.validate().map_err(|e| ScenarioError::Line {
            path: path.to_string(),
            line: 0,
            what: format!("plant: {e}"),
        })?;
        s.timeline.sort_by(|a, b| a.0.total_cmp(&b.0));
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_full_scenario() {
        let s = Scenario::parse(
            "plant armax\nseed 9\ngains 230 90 # root locus\nduration 12\n\
             at 2 step 0.5\nat 1 mode guided\nat 5 disturbance 40\ncheck overshoot_pct < 25\n",
            "x.scn",
        )
        .unwrap();
        assert_eq!(s.plant.model, Model::Armax);
        assert_eq!((s.seed, s.kp, s.ki, s.duration_s), (9, 230.0, 90.0, 12.0));
        assert_eq!(s.timeline[0], (1.0, Action::Mode(4)));
        assert_eq!(s.timeline[1], (2.0, Action::Step(0.5)));
        assert_eq!(s.checks[0].metric, "overshoot_pct");
        assert_eq!(s.checks[0].to_s, f64::INFINITY);
        let p = Scenario::parse("param YAW_CTRL 1\ngyro_bias 1\n", "p").unwrap();
        assert_eq!(p.params, vec![("YAW_CTRL".to_string(), 1.0)]);
        assert_eq!(p.gyro_bias_deg_s, 1.0);
        let w = Scenario::parse("check heading_rms_deg < 3 from 10 to 60\n", "w").unwrap();
        assert_eq!((w.checks[0].from_s, w.checks[0].to_s), (10.0, 60.0));
        assert_eq!(w.checks[0].describe(), "heading_rms_deg < 3 from 10 to 60");
    }

    #[test]
    fn errors_name_file_and_line() {
        for (text, line, what) in [
            ("seed 1\nbogus 3\n", 2, "unknown directive"),
            ("at 1 mode AUTO\n", 1, "rovpilot flies"),
            ("at x step 1\n", 1, "not a finite number"),
            ("\n\ncheck speed < 3\n", 3, "unknown metric"),
            ("gains 1\n", 1, "expected 3"),
            ("check bounce_back_deg < 2 from\n", 1, "expected `check"),
            ("check heading_rms_deg < 2 from 5 to 1\n", 1, "from < to"),
            (
                "check heading_rms_deg < 2 since 5\n",
                1,
                "expected from or to",
            ),
            ("at 1 stick 2\n", 1, "within -1..1"),
            ("plant nope\n", 1, "unknown plant"),
            ("param NOPE 1\n", 1, "param:"),
            ("param YAW_CTRL 7\n", 1, "param:"),
            ("gyro_bias 500\n", 1, "within -100..100"),
        ] {
            let e = Scenario::parse(text, "s.scn").unwrap_err().to_string();
            assert!(e.starts_with(&format!("s.scn:{line}:")), "{e}");
            assert!(e.contains(what), "{e}");
        }
    }
}
