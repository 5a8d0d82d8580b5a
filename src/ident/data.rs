//! Input and output of an experiment, on a uniform time grid: from a `.tlog`
//! (rovpilot's or MAVProxy's) or a CSV.
//!
//! Where the log holds the board's own frames (the daemon's `.tlog`, or a
//! ground station's on an endpoint that says `board=forward`), everything is on the
//! board's clock, so a SITL run at any `--speed` identifies the same:
//! - input (differential PWM, half the difference of the rear thrusters'
//!   pulses): what the board reports it applied over each sample period
//!   (SERVO_OUTPUT_RAW from component 158), or else the command the daemon
//!   sent after each sample (RC_CHANNELS_OVERRIDE to component 158);
//! - output: the board gyro's yaw rate (SCALED_IMU from component 158, the
//!   rate over each sample period) summed over the sample times.
//!
//! Otherwise (an ArduSub vehicle's log), the log's own stamps:
//! input from SERVO_OUTPUT_RAW (or board commands), output from ATTITUDE
//! (or else the SCALED_IMU gyro integrated); such an experiment must run in
//! real time. The input is held between commands, the output interpolated.

use mavlink::dialects::ardupilotmega::MavMessage;

use super::IdentError;
use crate::mav::Frame;
use crate::mav::BOARD_COMP_ID;

/// A uniformly sampled experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    pub dt_s: f64,
    /// Differential PWM applied over each sample period.
    pub u_pwm: Vec<f64>,
    /// Yaw, unwrapped, relative to the first sample.
    pub yaw_rad: Vec<f64>,
}

fn unwrap_from(prev: Option<f64>, a: f64) -> f64 {
    match prev {
        Some(p) => a + std::f64::consts::TAU * ((p - a) / std::f64::consts::TAU).round(),
        None => a,
    }
}

/// The longest record identification takes: a week at 50 Hz.
pub const MAX_SAMPLES: usize = 30_000_000;

/// Puts (time, value) events on a grid of `dt_s` over the span both cover.
pub fn resample(u: &[(f64, f64)], y: &[(f64, f64)], dt_s: f64) -> Result<Record, IdentError> {
    if u.is_empty() || y.len() < 2 {
        return Err(IdentError::NoData(
            "needs thruster commands and at least two attitude samples".into(),
        ));
    }
    let t0 = u[0].0.max(y[0].0);
    let t1 = u[u.len() - 1].0.min(y[y.len() - 1].0);
    if t1 <= t0 + 10.0 * dt_s {
        return Err(IdentError::NoData(
            "input and output hardly overlap in time".into(),
        ));
    }
    let span = (t1 - t0) / dt_s;
    if span.is_nan() || span >= MAX_SAMPLES as f64 {
        return Err(IdentError::NoData(format!(
            "the record spans {:.3e} s: over {MAX_SAMPLES} samples of {dt_s} s (times in ms instead of s?)",
            t1 - t0
        )));
    }
    let n = span.floor() as usize;
    let (mut iu, mut iy) = (0usize, 0usize);
    let mut rec = Record {
        dt_s,
        u_pwm: Vec::with_capacity(n),
        yaw_rad: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = t0 + k as f64 * dt_s;
        // Events that fall on a grid point belong to it, rounding aside
        // (a board's samples are exactly on the grid).
        let tol = 1e-6 * dt_s;
        while iu + 1 < u.len() && u[iu + 1].0 <= t + tol {
            iu += 1;
        }
        while iy + 2 < y.len() && y[iy + 1].0 <= t + tol {
            iy += 1;
        }
        let (ta, ya) = y[iy];
        let (tb, yb) = y[iy + 1];
        let w = if tb > ta {
            ((t - ta) / (tb - ta)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        rec.u_pwm.push(u[iu].1);
        rec.yaw_rad.push(ya + w * (yb - ya));
    }
    let y0 = rec.yaw_rad[0];
    rec.yaw_rad.iter_mut().for_each(|y| *y -= y0);
    Ok(rec)
}

/// Time-stamped values.
type Events = Vec<(f64, f64)>;

/// (log stamp, the sender's own time, value).
type Stamped = Vec<(f64, f64, f64)>;

/// What a `.tlog` holds for identification, gathered in one pass.
#[derive(Default)]
struct Collector {
    // The board's clock: a command in force between board samples.
    bc_u: Events,
    bc_y: Events,
    bc_cmd: Option<f64>,
    bc_last: Option<(f64, f64)>,
    bc_pending: bool,
    bc_broken: bool,
    // The board's own report of the pulses it applied (SERVO_OUTPUT_RAW
    // from component 158, just before its sample).
    bs_u: Events,
    bs_pending: Option<f64>,
    // The log's stamps.
    board_cmd: Events,
    servo: Stamped,
    att: Events,
    yaw_prev: Option<f64>,
    board_gyro: Stamped,
    gyro: Stamped,
}

impl Collector {
    fn push(&mut self, t_us: u64, f: &Frame) {
        if !matches!(f.msg_id(), 70 | 36 | 30 | 26) {
            return;
        }
        let t = t_us as f64 * 1e-6;
        match f.decode() {
            Ok(MavMessage::RC_CHANNELS_OVERRIDE(o))
                if o.target_component == BOARD_COMP_ID
                    && [o.chan1_raw, o.chan2_raw]
                        .iter()
                        .all(|c| *c != 0 && *c != u16::MAX) =>
            {
                let u = (o.chan1_raw as f64 - o.chan2_raw as f64) / 2.0;
                self.bc_cmd = Some(u);
                self.board_cmd.push((t, u));
            }
            Ok(MavMessage::SERVO_OUTPUT_RAW(s)) => {
                let u = (s.servo1_raw as f64 - s.servo2_raw as f64) / 2.0;
                if f.comp_id() == BOARD_COMP_ID {
                    self.bs_pending = Some(u);
                } else {
                    self.servo.push((t, s.time_usec as f64 * 1e-6, u));
                }
            }
            Ok(MavMessage::ATTITUDE(a)) if a.yaw.is_finite() => {
                let y = unwrap_from(self.yaw_prev, a.yaw as f64);
                self.yaw_prev = Some(y);
                self.att.push((t, y));
            }
            Ok(MavMessage::SCALED_IMU(m)) => {
                let own = m.time_boot_ms as f64 * 1e-3;
                let rate = m.zgyro as f64 * 1e-3;
                self.gyro.push((t, own, rate));
                if f.comp_id() == BOARD_COMP_ID {
                    self.board_gyro.push((t, own, rate));
                    self.board_sample(own, rate);
                }
            }
            _ => {}
        }
    }

    /// A board sample: the command in force since the previous one, and the
    /// turn the gyro reports.
    fn board_sample(&mut self, t: f64, rate: f64) {
        if let (Some(u), Some((tp, _))) = (self.bs_pending.take(), self.bc_last) {
            self.bs_u.push((tp, u));
        }
        if self.bc_pending {
            if let (Some(c), Some((tp, _))) = (self.bc_cmd, self.bc_last) {
                self.bc_u.push((tp, c));
            }
        }
        let yaw = match self.bc_last {
            Some((tp, yp)) if t > tp => yp + rate * (t - tp),
            Some((tp, yp)) if t == tp => yp,
            // The board restarted: its clock no longer orders the record.
            Some(_) => {
                self.bc_broken = true;
                return;
            }
            None => 0.0,
        };
        self.bc_y.push((t, yaw));
        self.bc_last = Some((t, yaw));
        self.bc_pending = true;
    }

    fn finish(self, dt_s: f64) -> Result<Record, IdentError> {
        if !self.bc_broken && self.bc_y.len() >= 2 {
            // What the board says it applied, else the daemon's commands.
            if self.bs_u.len() >= 2 {
                return resample(&self.bs_u, &self.bc_y, dt_s);
            }
            if self.bc_u.len() >= 2 {
                return resample(&self.bc_u, &self.bc_y, dt_s);
            }
        }
        let input = if self.board_cmd.is_empty() {
            on_own_clock(&self.servo)
        } else {
            self.board_cmd
        };
        // The board's gyro (the plant's own motion, before the daemon's
        // estimator), else ATTITUDE, else any gyro: each rate is the mean
        // over its sample period, summed over the sender's own sample times.
        let output = if self.board_gyro.len() >= 2 {
            on_own_clock(&summed(&self.board_gyro))
        } else if self.att.len() >= 2 {
            self.att
        } else {
            summed(&self.gyro).iter().map(|&(t, _, y)| (t, y)).collect()
        };
        if input.is_empty() {
            return Err(IdentError::NoData(
                "no thruster commands (RC_CHANNELS_OVERRIDE to the board, or SERVO_OUTPUT_RAW)"
                    .into(),
            ));
        }
        if output.len() < 2 {
            return Err(IdentError::NoData("no ATTITUDE or SCALED_IMU".into()));
        }
        Ok(align_input(resample(&input, &output, dt_s)?))
    }
}

/// Gyro rates summed to a heading, keeping each sample's stamps.
fn summed(g: &[(f64, f64, f64)]) -> Stamped {
    let mut out = Vec::with_capacity(g.len());
    let mut acc = 0.0;
    for (i, &(t, own, r)) in g.iter().enumerate() {
        if i > 0 {
            let dt = own - g[i - 1].1;
            acc += r * if dt > 0.0 && dt < 1.0 {
                dt
            } else {
                t - g[i - 1].0
            };
        }
        out.push((t, own, acc));
    }
    out
}

/// (log stamp, sender's own time, value) as (time, value) on the sender's
/// clock moved onto the log's: by the smallest stamp-minus-own-time, the
/// frame that travelled fastest. Removes the link's jitter; falls back to
/// the stamps when the sender's clock jumps.
fn on_own_clock(v: &[(f64, f64, f64)]) -> Events {
    let offset = v
        .iter()
        .map(|(t, own, _)| t - own)
        .fold(f64::INFINITY, f64::min);
    let monotonic = v.windows(2).all(|w| w[1].1 >= w[0].1);
    v.iter()
        .map(|&(t, own, x)| {
            if monotonic && offset.is_finite() {
                (own + offset, x)
            } else {
                (t, x)
            }
        })
        .collect()
}

/// The experiment in a `.tlog`'s frames (with their stamps, µs).
pub fn from_tlog(frames: &[(u64, Frame)], dt_s: f64) -> Result<Record, IdentError> {
    let mut c = Collector::default();
    for (t, f) in frames {
        c.push(*t, f);
    }
    c.finish(dt_s)
}

/// The experiment in a `.tlog` file, read frame by frame (an hour of data
/// never sits in memory as frames).
pub fn from_tlog_file(path: &std::path::Path, dt_s: f64) -> Result<Record, IdentError> {
    let bytes =
        std::fs::read(path).map_err(|e| IdentError::NoData(format!("{}: {e}", path.display())))?;
    let mut c = Collector::default();
    crate::tlog::for_each(&bytes, |t, f| c.push(t, &f));
    c.finish(dt_s)
}

/// Samples the input may be moved by when aligning a ground station's log.
const MAX_SHIFT: isize = 10;

/// A ground station hears the thruster outputs and the gyro on two streams,
/// each stamped when sent: their relative timing is off by up to a few
/// samples. Moves the input by the shift (within +-10 samples) whose ARX(2,2)
/// fit leaves the smallest one-step error, as a delay estimate would.
fn align_input(rec: Record) -> Record {
    let n = rec.u_pwm.len() as isize;
    if n < 20 * MAX_SHIFT {
        return rec;
    }
    let shifted = |s: isize| -> (Vec<f64>, Vec<f64>) {
        let lo = MAX_SHIFT;
        let hi = n - MAX_SHIFT;
        let u = (lo..hi).map(|k| rec.u_pwm[(k + s) as usize]).collect();
        let y = (lo..hi).map(|k| rec.yaw_rad[k as usize]).collect();
        (u, y)
    };
    let sse = |s: isize| {
        let (u, y) = shifted(s);
        super::fit::arx(&u, &y, 2, 2, 1)
            .map(|m| {
                super::fit::prediction_errors(&m, &u, &y)
                    .iter()
                    .map(|e| e * e)
                    .sum::<f64>()
            })
            .unwrap_or(f64::INFINITY)
    };
    let best = (-MAX_SHIFT..=MAX_SHIFT)
        .min_by(|a, b| sse(*a).total_cmp(&sse(*b)))
        .unwrap_or(0);
    let (u, y) = shifted(best);
    let y0 = y[0];
    Record {
        dt_s: rec.dt_s,
        u_pwm: u,
        yaw_rad: y.iter().map(|v| v - y0).collect(),
    }
}

/// A CSV with a header naming `t_s`, `u_pwm` and `yaw_rad` columns (others
/// ignored; `run.csv` of a scenario qualifies). Errors name the line.
pub fn from_csv(text: &str, path: &str, dt_s: f64) -> Result<Record, IdentError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or_else(|| IdentError::Csv {
        path: path.into(),
        line: 1,
        what: "empty file".into(),
    })?;
    let cols: Vec<&str> = header.split(',').map(|c| c.trim()).collect();
    let find = |name: &str| {
        cols.iter()
            .position(|c| *c == name)
            .ok_or_else(|| IdentError::Csv {
                path: path.into(),
                line: 1,
                what: format!("no `{name}` column (the header must name t_s, u_pwm and yaw_rad)"),
            })
    };
    let (it, iu, iy) = (find("t_s")?, find("u_pwm")?, find("yaw_rad")?);
    let (mut u, mut y) = (Vec::new(), Vec::new());
    let mut prev = None;
    for (i, line) in lines {
        let f: Vec<&str> = line.split(',').map(|c| c.trim()).collect();
        let get = |j: usize| -> Result<f64, IdentError> {
            f.get(j)
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| IdentError::Csv {
                    path: path.into(),
                    line: i + 1,
                    what: format!("column {} is not a number", j + 1),
                })
        };
        let (t, uv, yv) = (get(it)?, get(iu)?, get(iy)?);
        if u.last().is_some_and(|(tp, _)| t <= *tp) {
            return Err(IdentError::Csv {
                path: path.into(),
                line: i + 1,
                what: "times must increase".into(),
            });
        }
        let yv = unwrap_from(prev, yv);
        prev = Some(yv);
        u.push((t, uv));
        y.push((t, yv));
    }
    // Too little data is an error of this file, and says so.
    resample(&u, &y, dt_s).map_err(|e| match e {
        IdentError::NoData(what) => IdentError::NoData(format!("{path}: {what}")),
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_holds_the_input_and_interpolates_the_output() {
        let u = [(0.0, 10.0), (0.05, -10.0), (0.2, 0.0)];
        let y = [(0.0, 0.0), (0.1, -1.0), (0.3, -1.0)];
        let r = resample(&u, &y, 0.01).unwrap();
        assert_eq!(r.u_pwm.len(), 20);
        assert_eq!(r.u_pwm[4], 10.0);
        assert_eq!(r.u_pwm[5], -10.0);
        assert!((r.yaw_rad[5] + 0.5).abs() < 1e-12, "{}", r.yaw_rad[5]);
        assert!((r.yaw_rad[15] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn csv_errors_name_the_line() {
        let e = from_csv("t_s,u_pwm,yaw_rad\n0,1,0\n0.02,x,0\n", "a.csv", 0.02).unwrap_err();
        assert_eq!(e.to_string(), "a.csv:3: column 2 is not a number");
        let e = from_csv("t_s,u_pwm,yaw_rad\n0,1,0\n", "one-row.csv", 0.02).unwrap_err();
        assert!(e.to_string().contains("one-row.csv: "), "{e}");
        let e = from_csv("t_s,u_pwm,yaw_rad\n0,1,0\n1e15,1,0\n", "long.csv", 0.02).unwrap_err();
        assert!(e.to_string().contains("long.csv: the record spans"), "{e}");
        let e = from_csv("time,u\n", "b.csv", 0.02).unwrap_err();
        assert!(e.to_string().starts_with("b.csv:1: no `t_s` column"));
        let e = from_csv("t_s,u_pwm,yaw_rad\n0,1,0\n0,1,0\n", "c.csv", 0.02).unwrap_err();
        assert!(e.to_string().contains("c.csv:3: times must increase"));
    }
}
