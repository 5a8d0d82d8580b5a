//! ALT_HOLD (2), ArduSub's depth hold: the heading as in STABILIZE, and
//! the depth by ArduSub's position-velocity-acceleration cascade
//! ([`crate::control::depth`]), or with `DEPTH_CTRL` 1 by the stacked
//! LQI's depth row on the same shaped target. The throttle stick centred (within
//! THR_DZ) holds the depth; off centre, the vehicle climbs or dives at up
//! to PILOT_SPEED_UP / PILOT_SPEED_DN, reached and left at PILOT_ACCEL_Z,
//! so a released stick stops at its stopping point and holds there. At the
//! surface the target is held no higher than SURFACE_DEPTH. Refused, as
//! ArduSub refuses it, without a healthy depth sensor; if the sensor goes
//! while it flies, the vehicle falls back to STABILIZE and says so.

use mavlink::dialects::ardupilotmega::MavSeverity;

use super::{Cycle, EnterCtx, FlightMode, Mode, ModeInfo};
use crate::control::depth::{pilot_climb_rate_m_s, DepthController};
use crate::mixer::Demand;
use crate::params::Param;
use crate::vehicle::heading::HeadingHold;

pub static INFO: ModeInfo = ModeInfo {
    number: 2,
    name: "ALT_HOLD",
    requires_attitude: true,
    holds_heading: true,
    uses_pilot: true,
    auto: false,
    guided: false,
    make: || Box::new(AltHold::default()),
};

#[derive(Default)]
struct AltHold {
    ctl: DepthController,
}

impl FlightMode for AltHold {
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        let est = ctx.depth.check()?;
        // Bumpless: the integrator starts with the thrust applied now.
        self.ctl = DepthController::new(est.alt_m, est.climb_m_s, ctx.applied_heave_pwm as f64);
        super::engage_heading(ctx);
        Ok(())
    }

    fn run(&mut self, c: &mut Cycle<'_>) -> Demand {
        let Some(a) = c.attitude else {
            return Demand::default();
        };
        let yaw_pwm = super::pilot_heading(c, &a);
        let Ok(est) = c.depth.check() else {
            c.requests.switch_to = Some((
                Mode::STABILIZE,
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Depth sensor error: ALT_HOLD to STABILIZE".into(),
            ));
            return Demand { yaw_pwm, ..c.pilot };
        };
        let heave_pwm = depth_cycle(&mut self.ctl, c, &est, |c, lim| {
            let dz = c.params.value(Param::THR_DZ) as f64 / 1000.0;
            pilot_climb_rate_m_s(c.heave_stick as f64, dz, lim)
        });
        Demand {
            surge_pwm: c.pilot.surge_pwm,
            yaw_pwm,
            heave_pwm,
        }
    }

    fn exit(&mut self, hold: &mut HeadingHold) {
        hold.finish_release();
    }
}

/// One cycle of the depth controller with the climb rate `climb` asks for;
/// a still command at the surface holds no higher than SURFACE_DEPTH (as
/// ArduSub's `control_depth`). Returns the vertical thrust, us (up).
pub(super) fn depth_cycle(
    ctl: &mut DepthController,
    c: &mut Cycle<'_>,
    est: &crate::sensors::depth::DepthEstimate,
    climb: impl Fn(&Cycle<'_>, &crate::control::depth::PscLimits) -> f64,
) -> f32 {
    let lim = super::psc_limits(c.params);
    let gains = super::psc_gains(c.params);
    let rate = climb(c, &lim);
    let dt = c.dt_s as f64;
    ctl.set_climb_rate(rate, &lim, dt);
    if rate.abs() < 0.0005 && c.depth.at_surface() {
        ctl.limit_target_below(c.depth.surface_alt_m);
    }
    match super::lqi_gains(c.params) {
        Some(k) => ctl.update_lqi(est.alt_m, est.climb_m_s, &k, &lim, dt) as f32,
        None => ctl.update(
            est.alt_m,
            est.climb_m_s,
            est.accel_up_m_s2,
            &gains,
            &lim,
            dt,
        ) as f32,
    }
}
