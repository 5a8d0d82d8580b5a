//! SURFACE (9), as ArduSub flies it: with a healthy depth sensor, the
//! depth controller climbs at PILOT_SPEED_UP and, once above
//! SURFACE_DEPTH, hands over to ALT_HOLD, which holds the vehicle there;
//! without one, the vertical thruster pushes up at SURF_PWM (ArduSub's
//! SURFACE_NOBARO_THST) until the pilot leaves the mode. The heading is held
//! throughout; the pilot's sticks are ignored.

use mavlink::dialects::ardupilotmega::MavSeverity;

use super::{Cycle, EnterCtx, FlightMode, Mode, ModeInfo};
use crate::control::depth::DepthController;
use crate::mixer::Demand;
use crate::params::Param;

pub static INFO: ModeInfo = ModeInfo {
    number: 9,
    name: "SURFACE",
    requires_attitude: true,
    holds_heading: true,
    uses_pilot: false,
    auto: true,
    guided: false,
    make: || Box::new(Surface::default()),
};

#[derive(Default)]
struct Surface {
    /// The depth controller, when entered with a healthy sensor.
    ctl: Option<DepthController>,
}

impl FlightMode for Surface {
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        self.ctl = ctx
            .depth
            .check()
            .ok()
            .map(|e| DepthController::new(e.alt_m, e.climb_m_s, ctx.applied_heave_pwm as f64));
        super::engage_heading(ctx);
        Ok(())
    }

    fn run(&mut self, c: &mut Cycle<'_>) -> Demand {
        let Some(a) = c.attitude else {
            return Demand::default();
        };
        let yaw_pwm = c
            .hold
            .control(a.yaw_rad, a.yaw_rate_rad_s, c.dt_s, c.params);
        let open_loop = Demand {
            surge_pwm: 0.0,
            yaw_pwm,
            heave_pwm: c.params.value(Param::SURF_PWM),
        };
        let Some(ctl) = self.ctl.as_mut() else {
            return open_loop;
        };
        let Ok(est) = c.depth.check() else {
            // The sensor went: push up as without one.
            self.ctl = None;
            return open_loop;
        };
        if c.depth.at_surface() {
            c.requests.switch_to = Some((
                Mode::ALT_HOLD,
                MavSeverity::MAV_SEVERITY_INFO,
                "SURFACE: at the surface, holding depth".into(),
            ));
        }
        let heave_pwm = super::alt_hold::depth_cycle(ctl, c, &est, |_, lim| lim.speed_up_m_s);
        Demand {
            surge_pwm: 0.0,
            yaw_pwm,
            heave_pwm,
        }
    }
}
