//! `rovpilot experiment` and `rovpilot identify` (binary only): an
//! identification experiment driven as a ground station, and the fit of a
//! model to its log through the library's [`rovpilot::ident`].

use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use mavlink::dialects::ardupilotmega::*;

use super::args::{ExperimentArgs, IdentModel, IdentifyArgs};
use rovpilot::gcs_client::{gcs_heartbeat, Client};
use rovpilot::ident::signal::Excitation;
use rovpilot::ident::{self, data, Kind, Options};

/// ArduSub's MANUAL.
const MANUAL: u32 = 19;

/// Neutral sticks (ArduSub: z 500 is no vertical thrust).
fn sticks(r: i16) -> MavMessage {
    MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        r,
        z: 500,
        ..Default::default()
    })
}

/// Armed and mode, from the autopilot's heartbeats among `frames`.
fn state(f: &rovpilot::mav::Frame) -> Option<(bool, u32)> {
    if f.msg_id() != 0 || f.comp_id() != 1 {
        return None;
    }
    match f.decode() {
        Ok(MavMessage::HEARTBEAT(h)) => Some((
            h.base_mode
                .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            h.custom_mode,
        )),
        _ => None,
    }
}

/// Whether the board's own frames (component 158) reach this client: only
/// on an endpoint whose URL says `board=forward`. A client's log without
/// them holds the vehicle's telemetry only, stamped on the host's clock,
/// which identifies a real-time experiment at best.
pub fn board_frames_reach(c: &mut Client) -> anyhow::Result<bool> {
    Ok(c.wait(Duration::from_millis(500), |f| {
        f.comp_id() == rovpilot::mav::BOARD_COMP_ID
    })?
    .is_some())
}

pub fn experiment(a: ExperimentArgs) -> anyhow::Result<()> {
    if !(a.amplitude.is_finite() && a.amplitude > 0.0) {
        bail!("--amplitude must be a positive number of PWM");
    }
    if !(a.period.is_finite() && a.period >= 0.04 && a.duration.is_finite() && a.duration > 0.0) {
        bail!("--period must be at least 0.04 s (two input ticks) and --duration positive");
    }
    let mut c = Client::connect(&a.connect)?;
    if let Some(p) = &a.tlog {
        c.record_to(rovpilot::tlog::TlogWriter::create(p)?);
    }
    // The input and output at the sample rate, for this client's own log.
    for id in [30u32, 36] {
        c.command(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [id as f32, 20_000.0, 0.0, 0.0],
        )?;
    }
    let hb = c
        .wait(Duration::from_secs(3), |f| state(f).is_some())?
        .context("no heartbeat from the autopilot")?;
    let (armed, mode) = state(&hb).context("heartbeat")?;
    if a.tlog.is_some() && !board_frames_reach(&mut c)? {
        eprintln!(
            "note: the board's frames do not reach this link, so this client's log holds only the \
             vehicle's telemetry; identify from the daemon's --log, or add ,board=forward to the \
             daemon's endpoint for this client (docs/running.md, Endpoints)"
        );
    }
    if !armed {
        if !a.arm {
            bail!(
                "the vehicle is disarmed: arm it first, or pass --arm to let the experiment arm it"
            );
        }
        let r = c.command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0])?;
        if r != 0 {
            bail!(
                "the vehicle refused to arm (result {r}): {:?}",
                c.statustexts.last()
            );
        }
    }
    if mode != MANUAL {
        let r = c.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, MANUAL as f32, 0.0, 0.0])?;
        if r != 0 {
            bail!("the vehicle refused MANUAL (result {r})");
        }
    }
    // Full stick is JS_GAIN_DEFAULT of the thrusters' symmetric span.
    let js = c.get_param("JS_GAIN_DEFAULT")? as f64;
    let (lo, hi) = (
        c.get_param("MOT_PWM_MIN")? as f64,
        c.get_param("MOT_PWM_MAX")? as f64,
    );
    let full = js * (hi - 1500.0).min(1500.0 - lo);
    if a.amplitude > full {
        bail!(
            "--amplitude {} PWM is more than full stick gives ({full:.0} PWM: JS_GAIN_DEFAULT {js} of the thrusters' span)",
            a.amplitude
        );
    }
    let mut sig = Excitation::new(a.signal, a.amplitude / full * 1000.0, a.period, a.seed);
    eprintln!(
        "experiment: {:?} of {} PWM, period {} s, for {} s (a mode change or disarm stops it)",
        a.signal, a.amplitude, a.period, a.duration
    );
    let t0 = Instant::now();
    let tick = Duration::from_millis(20);
    let mut next = t0;
    let mut stop = None;
    let mut ticks = 0u64;
    while t0.elapsed().as_secs_f64() < a.duration {
        let r = sig.at(t0.elapsed().as_secs_f64()).round() as i16;
        c.send(&sticks(r))?;
        // A ground station's heartbeat, once a second (the GCS failsafe).
        if ticks.is_multiple_of(50) {
            c.send(&gcs_heartbeat())?;
        }
        ticks += 1;
        c.poll(|f| match state(f) {
            Some((false, _)) => stop = Some("the vehicle was disarmed".to_string()),
            Some((true, m)) if m != MANUAL => stop = Some(format!("the mode changed (to {m})")),
            _ => {}
        });
        if let Some(why) = &stop {
            for _ in 0..10 {
                c.send(&sticks(0))?;
            }
            c.flush();
            let said = c
                .statustexts
                .last()
                .map(|t| format!(" (the vehicle said: {t})"))
                .unwrap_or_default();
            bail!(
                "experiment stopped after {:.1} s: {why}{said}; thrusters neutral",
                t0.elapsed().as_secs_f64()
            );
        }
        next += tick;
        if let Some(w) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(w);
        }
    }
    // Neutral, and a second of the vehicle settling in the log.
    let end = Instant::now() + Duration::from_secs(1);
    while Instant::now() < end {
        c.send(&sticks(0))?;
        c.send(&gcs_heartbeat())?;
        c.poll(|_| {});
        std::thread::sleep(tick);
    }
    c.flush();
    println!(
        "experiment done: {:.1} s of {:?}; identify it from the daemon's --log .tlog{}",
        a.duration,
        a.signal,
        a.tlog
            .as_ref()
            .map(|p| format!(" or from {}", p.display()))
            .unwrap_or_default()
    );
    Ok(())
}

pub fn identify(a: IdentifyArgs) -> anyhow::Result<()> {
    if !(a.dt.is_finite() && (0.001..=1.0).contains(&a.dt)) {
        bail!("--dt must be within 0.001..1 s");
    }
    let path = a.log.display().to_string();
    let is_csv = a
        .log
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let mut rec = if is_csv {
        let text = std::fs::read_to_string(&a.log).with_context(|| path.clone())?;
        data::from_csv(&text, &path, a.dt)?
    } else {
        data::from_tlog_file(&a.log, a.dt).with_context(|| path.clone())?
    };
    let n = rec.u_pwm.len();
    let at = |t: Option<f64>, default: usize| -> anyhow::Result<usize> {
        match t {
            None => Ok(default),
            Some(t) if t.is_finite() && t >= 0.0 => Ok(((t / a.dt) as usize).min(n)),
            Some(t) => bail!("--from/--to {t}: expected seconds >= 0"),
        }
    };
    let (i0, i1) = (at(a.from, 0)?, at(a.to, n)?);
    if i1 <= i0 {
        bail!(
            "--from must come before --to (the record is {:.1} s)",
            n as f64 * a.dt
        );
    }
    rec.u_pwm = rec.u_pwm[i0..i1].to_vec();
    rec.yaw_rad = rec.yaw_rad[i0..i1]
        .iter()
        .map(|y| y - rec.yaw_rad[i0])
        .collect();
    if let Some(p) = &a.csv {
        let mut text = String::from("t_s,u_pwm,yaw_rad\n");
        for (k, (u, y)) in rec.u_pwm.iter().zip(&rec.yaw_rad).enumerate() {
            text.push_str(&format!("{:.3},{u},{y}\n", k as f64 * a.dt));
        }
        std::fs::write(p, text).with_context(|| p.display().to_string())?;
    }
    let kind = match a.model {
        IdentModel::Tf => Kind::Tf,
        IdentModel::Arx => Kind::Arx,
        IdentModel::Armax => Kind::Armax,
    };
    let opts = Options {
        na: a.na,
        nb: a.nb.unwrap_or(if kind == Kind::Tf { 1 } else { 2 }),
        nc: a.nc,
        nk: a.nk,
        validation_fraction: a.validation,
    };
    let id = ident::identify(&rec, kind, &opts)?;
    if let Some(out) = &a.out {
        std::fs::write(
            out,
            format!(
                "# rovpilot identify {} --model {:?}: fit {:.1} %, ACF {}, CCF {}\n{}\n",
                path,
                kind,
                id.fit_pct,
                if id.acf_pass { "pass" } else { "fail" },
                if id.ccf_pass { "pass" } else { "fail" },
                id.plant
            ),
        )
        .with_context(|| out.display().to_string())?;
    }
    if a.json {
        println!("{}", serde_json::to_string(&id)?);
        return Ok(());
    }
    let pass = |b: bool| if b { "pass" } else { "FAIL" };
    println!(
        "{} from {} ({} samples at {} s, the last {:.0} % for validation)",
        format!("{kind:?}").to_uppercase(),
        path,
        id.samples,
        id.dt_s,
        100.0 * a.validation
    );
    println!("  num {:?}", id.num);
    println!("  den {:?}", id.den);
    println!("  poles {:?}, DC gain {:.5} rad/PWM", id.poles, id.dc_gain);
    if id.delay_s > 0.0 {
        println!("  plus an input delay of {:.3} s", id.delay_s);
    }
    println!("  fit on validation data {:.1} %", id.fit_pct);
    let w = &id.residuals;
    println!(
        "  residual autocorrelation: {} (Q {:.1}, limit {:.1}; largest {:.3}, band {:.3})",
        pass(w.acf_pass),
        w.acf_q,
        w.acf_q_limit,
        w.acf_max,
        w.band
    );
    println!(
        "  input-residual cross-correlation: {} (Q {:.1}, limit {:.1}; largest {:.3})",
        pass(w.ccf_pass),
        w.ccf_q,
        w.ccf_q_limit,
        w.ccf_max
    );
    println!("  as a plant: --plant '{}'", id.plant);
    Ok(())
}
