//! STABILIZE (0): heading hold; the yaw stick turns the held heading at up
//! to YAW_RATE_MAX; when it returns to centre the vehicle is braked to a
//! stop (YAW_BRK_P/I) and the heading it stopped at is held (the release
//! rule of [`crate::vehicle::heading`]); surge and heave pass through from
//! the sticks. With YAW_CTRL 1, ArduSub's own heading hold instead
//! (its 250 ms zero-rate release, then the heading is captured).

use super::{Cycle, EnterCtx, FlightMode, ModeInfo};
use crate::mixer::Demand;
use crate::vehicle::heading::HeadingHold;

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
        let yaw_pwm = super::pilot_heading(c, &a);
        Demand { yaw_pwm, ..c.pilot }
    }

    fn exit(&mut self, hold: &mut HeadingHold) {
        // A brake does not outlive the mode: the next one holds the heading
        // reached, with the brake's thrust.
        hold.finish_release();
    }
}
