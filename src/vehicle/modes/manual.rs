//! MANUAL (19): the pilot's sticks drive the thrusters directly; nothing
//! is held.

use super::{Cycle, EnterCtx, FlightMode, ModeInfo};
use crate::mixer::Demand;

pub static INFO: ModeInfo = ModeInfo {
    number: 19,
    name: "MANUAL",
    requires_attitude: false,
    holds_heading: false,
    uses_pilot: true,
    auto: false,
    guided: false,
    make: || Box::new(Manual),
};

struct Manual;

impl FlightMode for Manual {
    fn enter(&mut self, _ctx: &mut EnterCtx<'_>) -> Result<(), String> {
        Ok(())
    }

    fn run(&mut self, cycle: &mut Cycle<'_>) -> Demand {
        cycle.pilot
    }
}
