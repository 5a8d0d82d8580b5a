//! SURFACE (9): the vertical thruster pushes up at SURF_PWM while the
//! heading is held; the pilot's sticks are ignored.

use super::{Cycle, EnterCtx, FlightMode, ModeInfo};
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
    make: || Box::new(Surface),
};

struct Surface;

impl FlightMode for Surface {
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        super::engage_heading(ctx);
        Ok(())
    }

    fn run(&mut self, c: &mut Cycle<'_>) -> Demand {
        let Some(a) = c.attitude else {
            return Demand::default();
        };
        Demand {
            surge_pwm: 0.0,
            yaw_pwm: c
                .hold
                .control(a.yaw_rad, a.yaw_rate_rad_s, c.dt_s, c.params),
            heave_pwm: c.params.value(Param::SURF_PWM),
        }
    }
}
