//! The heading controller the heading modes share (STABILIZE, GUIDED,
//! SURFACE): the heading target, GUIDED's slew towards a new one,
//! STABILIZE's stick steering and relatch, and the paper's PI controller.
//!
//! In: attitude samples, the yaw stick, heading commands. Out: differential
//! thrust (PWM offset). Pure; the modes in [`super::modes`] call it.

use crate::control::pi::{Pi, PiConfig};
use crate::model::wrap_pi;
use crate::params::ParamStore;

/// After the yaw stick returns to centre, the heading is latched this much later.
pub const RELATCH_DELAY_US: u64 = 250_000;

/// Heading hold's state.
#[derive(Debug, Clone, Default)]
pub struct HeadingHold {
    /// Heading being held, rad, wrapped to (-pi, pi].
    pub target_rad: f32,
    /// GUIDED: signed angle still to turn and the rate to turn it at.
    pub(super) slew: Option<(f32, f32)>,
    /// STABILIZE: the yaw stick was outside the dead zone at the last cycle.
    stick_active: bool,
    /// STABILIZE: board time the stick returned to centre.
    released_at_us: Option<u64>,
    /// The controller.
    pub pi: Pi,
    /// Board time of the last control cycle.
    pub(super) last_sample_us: Option<u64>,
}

/// The PI controller's settings from the parameters (its group,
/// [`super::gains::HEADING`]).
pub fn pi_config(p: &ParamStore) -> PiConfig {
    super::gains::HEADING.config(p)
}

impl HeadingHold {
    /// Holds `yaw` from now on.
    pub fn latch(&mut self, yaw_rad: f32) {
        self.target_rad = wrap_pi(yaw_rad);
        self.slew = None;
        self.stick_active = false;
        self.released_at_us = None;
    }

    /// Seconds since the last cycle's sample (0 after a gap of more than
    /// 0.5 s or out-of-order samples), and remembers this one.
    pub fn advance(&mut self, sample_us: u64) -> f32 {
        let dt_s = match self.last_sample_us {
            Some(t) if sample_us > t && sample_us - t <= 500_000 => (sample_us - t) as f32 * 1e-6,
            _ => 0.0,
        };
        self.last_sample_us = Some(sample_us);
        dt_s
    }

    /// Takes over without a jump of the thrusters: the current heading is
    /// latched and the integrator preloaded with the yaw thrust being applied
    /// (none while disarmed). Between heading modes nothing is reset, so the
    /// target and integrator carry over.
    pub fn engage(
        &mut self,
        from_requires_attitude: bool,
        yaw_now: Option<(u64, f32)>,
        applied_yaw_pwm: f32,
        armed: bool,
        cfg: &PiConfig,
    ) {
        if from_requires_attitude {
            return;
        }
        if let Some((_, yaw)) = yaw_now {
            self.latch(yaw);
        }
        self.pi
            .preload(if armed { applied_yaw_pwm } else { 0.0 }, cfg);
        self.last_sample_us = yaw_now.map(|(t, _)| t);
    }

    /// STABILIZE: outside the dead zone the yaw stick turns the target at up
    /// to `rate_max_rad_s`; back in it, the heading then reached is latched
    /// [`RELATCH_DELAY_US`] later, so the vehicle does not bounce back.
    pub fn steer(
        &mut self,
        stick: f32,
        dead_zone: f32,
        rate_max_rad_s: f32,
        sample_us: u64,
        yaw_rad: f32,
        dt_s: f32,
    ) {
        if stick.abs() > dead_zone {
            let s = (stick.abs() - dead_zone) / (1.0 - dead_zone).max(1e-3) * stick.signum();
            self.target_rad = wrap_pi(self.target_rad + s * rate_max_rad_s * dt_s);
            self.stick_active = true;
            self.released_at_us = None;
        } else if self.stick_active {
            self.stick_active = false;
            self.released_at_us = Some(sample_us);
        }
        if let Some(t) = self.released_at_us {
            if sample_us.saturating_sub(t) >= RELATCH_DELAY_US {
                self.latch(yaw_rad);
            }
        }
    }

    /// GUIDED: moves the target along a slew begun by CONDITION_YAW.
    pub fn slew(&mut self, dt_s: f32) {
        if let Some((remaining, rate)) = self.slew {
            let step = (rate * dt_s).min(remaining.abs()) * remaining.signum();
            self.target_rad = wrap_pi(self.target_rad + step);
            let left = remaining - step;
            self.slew = (left.abs() > 1e-6).then_some((left, rate));
        }
    }

    /// The controller's differential thrust towards the target, PWM.
    pub fn control(&mut self, yaw_rad: f32, dt_s: f32, params: &ParamStore) -> f32 {
        self.pi
            .update(self.target_rad, yaw_rad, dt_s, &pi_config(params))
    }
}
