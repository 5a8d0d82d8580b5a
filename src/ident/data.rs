//! Input and output of an experiment, on a uniform time grid: from a `.tlog`
//! (rovpilot's or MAVProxy's) or a CSV.
//!
//! From a daemon's own `.tlog`, which holds the board's link, everything is
//! on the board's clock, so a SITL run at any `--speed` identifies the same:
//! - input (differential PWM, half the difference of the rear thrusters'
//!   pulses): the thruster command the daemon sent after each IMU sample
//!   (RC_CHANNELS_OVERRIDE to component 158), held until the next sample;
//! - output: the board gyro's yaw rate (SCALED_IMU from component 158, the
//!   rate over each sample period) summed over the sample times.
//!
//! Otherwise (a ground station's log, MAVProxy's), the log's own stamps:
//! input from SERVO_OUTPUT_RAW (or board commands), output from ATTITUDE
//! (or else the SCALED_IMU gyro integrated); such an experiment must run in
//! real time. The input is held between commands, the output interpolated.

use mavlink::dialects::ardupilotmega::MavMessage;

use super::IdentError;
use crate::mav::Frame;
use crate::sitl::board::BOARD_COMP_ID;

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
    let n = ((t1 - t0) / dt_s).floor() as usize;
    let (mut iu, mut iy) = (0usize, 0usize);
    let mut rec = Record {
        dt_s,
        u_pwm: Vec::with_capacity(n),
        yaw_rad: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = t0 + k as f64 * dt_s;
        while iu + 1 < u.len() && u[iu + 1].0 <= t {
            iu += 1;
        }
        while iy + 2 < y.len() && y[iy + 1].0 <= t {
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

/// Input and output on the board's clock, if the log holds the board link.
fn board_clock(frames: &[(u64, Frame)]) -> Option<(Events, Events)> {
    let (mut u, mut y) = (Vec::new(), Vec::new());
    let mut cmd: Option<f64> = None;
    let mut last: Option<(f64, f64)> = None; // (time, yaw) of the last sample
    let mut pending = false; // a sample waits for the command that follows it
    for (_, f) in frames {
        match f.decode() {
            Ok(MavMessage::RC_CHANNELS_OVERRIDE(o))
                if o.target_component == BOARD_COMP_ID
                    && [o.chan1_raw, o.chan2_raw]
                        .iter()
                        .all(|c| *c != 0 && *c != u16::MAX) =>
            {
                cmd = Some((o.chan1_raw as f64 - o.chan2_raw as f64) / 2.0);
            }
            Ok(MavMessage::SCALED_IMU(m)) if f.comp_id() == BOARD_COMP_ID => {
                let t = m.time_boot_ms as f64 * 1e-3;
                // The command in force from the previous sample to this one.
                if pending {
                    if let (Some(c), Some((tp, _))) = (cmd, last) {
                        u.push((tp, c));
                    }
                }
                let yaw = match last {
                    Some((tp, yp)) if t > tp => yp + m.zgyro as f64 * 1e-3 * (t - tp),
                    Some((tp, yp)) if t == tp => yp,
                    // The board restarted: a new record would begin here.
                    Some(_) => return None,
                    None => 0.0,
                };
                y.push((t, yaw));
                last = Some((t, yaw));
                pending = true;
            }
            _ => {}
        }
    }
    (u.len() >= 2 && y.len() >= 2).then_some((u, y))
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

/// The experiment in a `.tlog` (frames with their stamps, µs).
pub fn from_tlog(frames: &[(u64, Frame)], dt_s: f64) -> Result<Record, IdentError> {
    if let Some((u, y)) = board_clock(frames) {
        return resample(&u, &y, dt_s);
    }
    let (mut board_cmd, mut servo, mut att) = (vec![], vec![], vec![]);
    // Gyro samples (log stamp, own time s, rate): the board's, and any.
    let (mut board_gyro, mut gyro) = (vec![], vec![]);
    let mut yaw_prev = None;
    for (t_us, f) in frames {
        let t = *t_us as f64 * 1e-6;
        match f.decode() {
            Ok(MavMessage::RC_CHANNELS_OVERRIDE(o))
                if o.target_component == BOARD_COMP_ID
                    && [o.chan1_raw, o.chan2_raw]
                        .iter()
                        .all(|c| *c != 0 && *c != u16::MAX) =>
            {
                board_cmd.push((t, (o.chan1_raw as f64 - o.chan2_raw as f64) / 2.0));
            }
            Ok(MavMessage::SERVO_OUTPUT_RAW(s)) => {
                servo.push((
                    t,
                    s.time_usec as f64 * 1e-6,
                    (s.servo1_raw as f64 - s.servo2_raw as f64) / 2.0,
                ));
            }
            Ok(MavMessage::ATTITUDE(a)) if a.yaw.is_finite() => {
                let y = unwrap_from(yaw_prev, a.yaw as f64);
                yaw_prev = Some(y);
                att.push((t, y));
            }
            Ok(MavMessage::SCALED_IMU(m)) => {
                let g = (t, m.time_boot_ms as f64 * 1e-3, m.zgyro as f64 * 1e-3);
                if f.comp_id() == BOARD_COMP_ID {
                    board_gyro.push(g);
                }
                gyro.push(g);
            }
            _ => {}
        }
    }
    let input = if board_cmd.is_empty() {
        on_own_clock(&servo)
    } else {
        board_cmd
    };
    // The board's gyro (the plant's own motion, before the daemon's
    // estimator), else ATTITUDE, else any gyro: each rate is the mean over
    // its sample period, summed over the sender's own sample times and
    // placed at the log's stamps.
    let sum = |g: &[(f64, f64, f64)]| {
        let mut y = Vec::with_capacity(g.len());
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
            y.push((t, acc));
        }
        y
    };
    let output = if board_gyro.len() >= 2 {
        on_own_clock(
            &sum(&board_gyro)
                .iter()
                .zip(&board_gyro)
                .map(|(y, g)| (y.0, g.1, y.1))
                .collect::<Vec<_>>(),
        )
    } else if att.len() >= 2 {
        att
    } else {
        sum(&gyro)
    };
    if input.is_empty() {
        return Err(IdentError::NoData(
            "no thruster commands (RC_CHANNELS_OVERRIDE to the board, or SERVO_OUTPUT_RAW)".into(),
        ));
    }
    if output.len() < 2 {
        return Err(IdentError::NoData("no ATTITUDE or SCALED_IMU".into()));
    }
    let rec = resample(&input, &output, dt_s)?;
    Ok(align_input(rec))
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
    resample(&u, &y, dt_s)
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
        let e = from_csv("time,u\n", "b.csv", 0.02).unwrap_err();
        assert!(e.to_string().starts_with("b.csv:1: no `t_s` column"));
        let e = from_csv("t_s,u_pwm,yaw_rad\n0,1,0\n0,1,0\n", "c.csv", 0.02).unwrap_err();
        assert!(e.to_string().contains("c.csv:3: times must increase"));
    }
}
