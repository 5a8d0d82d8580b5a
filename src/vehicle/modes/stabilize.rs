//! STABILIZE (0): heading hold; the yaw stick turns the held heading at up
//! to YAW_RATE_MAX and a new heading is latched when it returns to centre;
//! surge and heave pass through from the sticks.

use super::{Cycle, EnterCtx, FlightMode, ModeInfo};
use crate::mixer::Demand;
use crate::params::Param;

pub static INFO: ModeInfo = ModeInfo {
    number: 0,
    name: "STABILIZE",
    requires_attitude: true,
    holds_heading: true,
    uses_pilot: true,
    auto: false,
    guided: false,
    make: || Box::new(Stabilize),
};

struct Stabilize;

impl FlightMode for Stabilize {
    fn enter(&mut self, ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        super::engage_heading(ctx);
        Ok(())
    }

    fn run(&mut self, c: &mut Cycle<'_>) -> Demand {
        let Some(a) = c.attitude else {
            return Demand::default();
        };
        c.hold.steer(
            c.yaw_stick,
            c.params.value(Param::YAW_DZ),
            c.params.value(Param::YAW_RATE_MAX).to_radians(),
            a.time_us,
            a.yaw_rad,
            c.dt_s,
        );
        let yaw_pwm = c.hold.control(a.yaw_rad, c.dt_s, c.params);
        Demand { yaw_pwm, ..c.pilot }
    }
}
