//! Autotuning ALT_HOLD on the vehicle: `rovpilot autotune --axis depth`.
//!
//! In: [`DepthAutotuneSettings`] (the vehicle's URL, the dive's step time,
//! length and seed, whether to arm, the report folder, the design method)
//! and an [`Observer`]. The stages:
//! 1. a dive in MANUAL driven as a ground station: seeded throttle steps
//!    between seven levels, each held `step_s`, kept off the surface and
//!    within `max_depth_m` (read from the vehicle's VFR_HUD), recorded by
//!    this client with the board's own frames (`board=forward`);
//! 2. the heave model identified from that log ([`super::identify_heave`]);
//! 3. the depth loop designed on it by the registry's method (GA by default;
//!    [`crate::tune::depth`]), the vehicle's own `PSC_*` the gains it keeps;
//! 4. the design and the vehicle's current gains flown side by side on the
//!    depth benchmark through the whole daemon in lock-step SITL
//!    ([`crate::benchmark::depth`]); the hold and bounce must be within the
//!    design's limits there;
//! 5. once confirmed, the law's parameters set (echoes checked), the old
//!    ones kept in `restore.parm` for `autotune --restore`.
//!
//! Out: a [`DepthAutotuned`], and in the report folder `dive.tlog`,
//! `heave.json`, `report.json` and `report.txt`.

use std::path::PathBuf;
use std::time::Duration;

use mavlink::dialects::ardupilotmega::*;

use super::autotune::{AutotuneError, Observer};
use super::experiment::{
    board_frames_reach, drive_in_manual, ready_in_manual, state, ExperimentError,
};
use super::identify_heave::{identify_heave, HeaveSettings};
use crate::control::depth::{PscGains, PscLimits};
use crate::control::depth_sim::{HeavePlant, Law};
use crate::gcs_client::Client;
use crate::tune::depth::design::{BOUNCE_MAX_M, HOLD_MAX_M};
use crate::tune::depth::{DepthDesign, DepthProblem};
use crate::tune::registry::{method, DesignSettings};

/// What to dive, design and set.
#[derive(Debug, Clone)]
pub struct DepthAutotuneSettings {
    pub connect: String,
    /// How long each throttle level is held (wall clock), s.
    pub step_s: f64,
    /// The dive's length (wall clock), s.
    pub duration_s: f64,
    /// The levels' seed.
    pub seed: u64,
    /// Arm a disarmed vehicle.
    pub arm: bool,
    /// The dive stays above this depth, m.
    pub max_depth_m: f64,
    /// BARO_SPEC_GRAV of the water.
    pub spec_grav: f64,
    pub report_dir: PathBuf,
    /// The registry's method (`ga`, `mpa`, `robust`, `root-locus`, `lqr`).
    pub method: String,
    pub design: DesignSettings,
    /// The searches' population and iterations.
    pub population: usize,
    pub iterations: usize,
}

/// What the autotune found and did.
#[derive(Debug, Clone)]
pub struct DepthAutotuned {
    pub design: DepthDesign,
    /// The vehicle's cascade before.
    pub previous: PscGains,
    /// The benchmark through the daemon: the current gains, then the design.
    pub verification: Vec<crate::benchmark::depth::DepthRow>,
    /// The parameters as the vehicle echoed them, if they were set.
    pub set: Vec<(String, f32)>,
    pub restore_file: Option<PathBuf>,
}

/// Throttle levels of the dive (MANUAL_CONTROL z; 500 neutral).
const LEVELS: [i16; 7] = [80, 200, 320, 420, 500, 580, 700];

/// The dive: seeded levels, the surface and the bottom guarded.
fn dive(s: &DepthAutotuneSettings, tlog: &std::path::Path) -> Result<u64, AutotuneError> {
    if !(s.step_s.is_finite() && s.step_s >= 0.1 && s.duration_s.is_finite() && s.duration_s > 0.0)
    {
        return Err(ExperimentError::Timing.into());
    }
    let mut c = Client::connect(&s.connect)?;
    c.record_to(crate::tlog::TlogWriter::create(tlog).map_err(ExperimentError::from)?);
    if !board_frames_reach(&mut c)? {
        return Err(AutotuneError::NoBoardFrames(s.connect.clone()));
    }
    let hb = c
        .wait(Duration::from_secs(3), |f| state(f).is_some())?
        .ok_or(ExperimentError::NoHeartbeat)?;
    let now = state(&hb).ok_or(ExperimentError::NoHeartbeat)?;
    ready_in_manual::<ExperimentError>(&mut c, now, s.arm)?;
    let mut x = s.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let depth_m = std::cell::Cell::new(0.0f64);
    let (mut z, mut next_level_s) = (500i16, 0.0);
    let ticks = drive_in_manual(
        &mut c,
        s.duration_s,
        &mut |t| {
            if t >= next_level_s {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                z = LEVELS[(x % LEVELS.len() as u64) as usize];
                if depth_m.get() < 0.4 && z > 420 {
                    z = 200;
                }
                if depth_m.get() > s.max_depth_m && z < 580 {
                    z = 700;
                }
                next_level_s += s.step_s;
            }
            throttle(z)
        },
        &mut |f| {
            if f.msg_id() == 74 && f.comp_id() == 1 {
                if let Ok(MavMessage::VFR_HUD(v)) = f.decode() {
                    depth_m.set(-(v.alt as f64));
                }
            }
        },
        &mut |_| {},
    )?;
    Ok(ticks)
}

fn throttle(z: i16) -> MavMessage {
    MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
        target: 1,
        z,
        ..Default::default()
    })
}

/// The vehicle's cascade, read.
fn read_psc(c: &mut Client) -> Result<PscGains, AutotuneError> {
    let mut g = PscGains::default();
    for (name, v) in [
        ("PSC_POSZ_P", &mut g.pos_p),
        ("PSC_VELZ_P", &mut g.vel_p),
        ("PSC_ACCZ_P", &mut g.acc_p),
        ("PSC_ACCZ_I", &mut g.acc_i),
        ("PSC_ACCZ_D", &mut g.acc_d),
        ("PSC_ACCZ_IMAX", &mut g.acc_imax),
        ("PSC_ACCZ_FLTE", &mut g.acc_filt_hz),
    ] {
        *v = c.get_param(name)? as f64;
    }
    Ok(g)
}

/// The whole depth autotune; see the module's documentation.
pub fn autotune_depth(
    s: &DepthAutotuneSettings,
    obs: &mut dyn Observer,
) -> Result<DepthAutotuned, AutotuneError> {
    let dir = &s.report_dir;
    std::fs::create_dir_all(dir).map_err(|err| AutotuneError::Path {
        path: dir.display().to_string(),
        err,
    })?;
    let m = method(&s.method).ok_or_else(|| {
        AutotuneError::Tune(crate::tune::TuneError::BadSetting {
            name: "method",
            want: "a method of the registry".into(),
            got: s.method.clone(),
        })
    })?;
    let mut text = String::new();
    let mut say = |obs: &mut dyn Observer, line: String| {
        obs.stage(&line);
        text.push_str(&line);
        text.push('\n');
    };
    let (previous, lim) = {
        let mut c = Client::connect(&s.connect)?;
        let lim = PscLimits::from_pilot_cm(
            c.get_param("PILOT_SPEED_UP")? as f64,
            c.get_param("PILOT_SPEED_DN")? as f64,
            c.get_param("PILOT_ACCEL_Z")? as f64,
        );
        (read_psc(&mut c)?, lim)
    };
    // 1. The dive.
    let tlog = dir.join("dive.tlog");
    say(obs, format!(
        "1. dive in MANUAL: seeded throttle steps of {} s for {} s, kept between 0.4 m and {} m; PSC_ACCZ_P {} PSC_ACCZ_I {} now",
        s.step_s, s.duration_s, s.max_depth_m, previous.acc_p, previous.acc_i
    ));
    let ticks = dive(s, &tlog)?;
    // 2. The heave model.
    let heave_file = dir.join("heave.json");
    let fit = identify_heave(&HeaveSettings {
        log: &tlog,
        spec_grav: s.spec_grav,
        validation_fraction: 1.0 / 3.0,
        from_s: None,
        to_s: None,
        out: Some(&heave_file),
    })
    .map_err(|e| AutotuneError::Heave(e.to_string()))?;
    say(obs, format!(
        "2. heave identified ({ticks} stick ticks, {} samples): inertia {:.2} kg, buoyancy {:+.3} N, drag {:.2} + {:.1}, full thrust down {:.3} m/s, fit {:.1} % through, {:.1} % 10 s ahead",
        fit.samples_used, fit.spec.inertia_kg(), fit.buoyancy_n, fit.spec.drag_lin_n_s_m,
        fit.spec.drag_quad_n_s2_m2, fit.top_speed_down_m_s(), fit.fit_pct, fit.fit_10s_pct
    ));
    // 3. The design on it.
    let problem = DepthProblem {
        plant: HeavePlant {
            spec: fit.spec,
            trim_buoyancy_n: fit.buoyancy_n,
        },
        base: previous,
        lim,
        seed: s.seed,
        population: s.population,
        iterations: s.iterations,
    };
    let design = (m.depth)(&s.design, &problem, &mut crate::tune::Quiet)?;
    let f = &design.figures;
    say(obs, format!(
        "3. {} on the identified model: {:?}; hold {:.4} m, bounce {:.4} m, overrun {:.4} m, effort tv {:.0} us; {}",
        m.name, design.params, f.hold_dev_m, f.bounce_m, f.overrun_m, f.effort_tv_pwm, design.linear.line()
    ));
    // 4. Verification through the daemon.
    let rows = crate::benchmark::depth::run_all(
        &[
            ("current".to_string(), Law::Psc(previous)),
            ("autotuned".to_string(), design.law),
        ],
        s.seed,
        &dir.join("verify"),
    )
    .map_err(|e| AutotuneError::Heave(e.to_string()))?;
    let tuned = &rows[1].figures;
    let meets = tuned.hold_dev_m <= HOLD_MAX_M && tuned.bounce_m <= BOUNCE_MAX_M;
    for r in &rows {
        say(obs, format!(
            "4. through the daemon (lock-step SITL), {}: hold {:.4} m, bounce {:.4} m, overrun {:.4} m, effort tv {:.0} us",
            r.name, r.figures.hold_dev_m, r.figures.bounce_m, r.figures.overrun_m, r.figures.effort_tv_pwm
        ));
    }
    say(
        obs,
        format!(
            "   requirements (hold <= {HOLD_MAX_M} m, bounce <= {BOUNCE_MAX_M} m) {}",
            if meets { "met" } else { "NOT met" }
        ),
    );
    let report = serde_json::json!({
        "heave": fit, "previous": crate::tune::depth::design::params_of(&Law::Psc(previous)),
        "design": design, "verification": rows, "requirements_met": meets,
    });
    std::fs::write(
        dir.join("report.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    let mut out = DepthAutotuned {
        design: design.clone(),
        previous,
        verification: rows,
        set: Vec::new(),
        restore_file: None,
    };
    if !meets {
        std::fs::write(dir.join("report.txt"), &text)?;
        return Err(AutotuneError::NotMet(dir.display().to_string()));
    }
    // 5. Confirmation, then the law on the vehicle.
    let what: Vec<String> = design
        .params
        .iter()
        .map(|(n, v)| format!("{n} {v:.3}"))
        .collect();
    if !obs.confirm_set(&what.join(", "))? {
        say(obs, "5. not set (not confirmed)".into());
        std::fs::write(dir.join("report.txt"), &text)?;
        return Ok(out);
    }
    let mut c = Client::connect(&s.connect)?;
    let mut old = vec![("DEPTH_CTRL", c.get_param("DEPTH_CTRL")?)];
    for (n, _) in &design.params {
        if *n != "DEPTH_CTRL" {
            old.push((n, c.get_param(n)?));
        }
    }
    let restore_file = dir.join("restore.parm");
    std::fs::write(
        &restore_file,
        crate::params::file::render_pairs("depth gains before rovpilot autotune", old, 0),
    )?;
    for (n, v) in &design.params {
        let echo = c.set_param(n, *v as f32)?;
        out.set.push((n.to_string(), echo));
    }
    say(
        obs,
        format!(
        "5. set {} (echoed); the old ones are in {}: rovpilot autotune --restore {} --connect {}",
        out.set.iter().map(|(n, v)| format!("{n} {v}")).collect::<Vec<_>>().join(", "),
        restore_file.display(), restore_file.display(), s.connect
    ),
    );
    std::fs::write(dir.join("report.txt"), &text)?;
    out.restore_file = Some(restore_file);
    Ok(out)
}
