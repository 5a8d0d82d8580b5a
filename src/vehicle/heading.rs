//! The heading controller the heading modes share (STABILIZE, GUIDED,
//! SURFACE): the heading target, GUIDED's slew towards a new one,
//! STABILIZE's stick steering and its release rule, and the paper's PI
//! controller.
//!
//! The release rule is ArduSub's (`ArduSub/mode_stabilize.cpp`: zero yaw
//! rate commanded for 250 ms after the stick centres, then the heading is
//! captured), with one difference this plant needs: the heading is captured
//! only once the vehicle has stopped ([`CAPTURE_RATE_RAD_S`] for
//! [`CAPTURE_QUIET_US`]), and the PI takes over with its integrator preloaded
//! with the thrust that holds it there. The paper's PI alone, capturing the
//! heading 250 ms after release with the integrator still carrying the turn's
//! drag, bounced back 12 deg after a 3 s full-rate yaw on eq 18.
//!
//! A commanded heading (GUIDED's CONDITION_YAW, an attitude target)
//! reaches the PI through its reference shaping (YAW_INPUT_TC,
//! [`crate::control::shaping`]); a heading the vehicle captured or is
//! steered to by the stick is the PI's target at once (the shaping is
//! snapped to it), so station keeping and the release are the loop's own.
//!
//! YAW_CTRL 1 replaces all of this by ArduSub's own heading hold
//! ([`crate::control::ardusub_yaw`]: its 250 ms zero-rate release, input
//! shaping, angle P and rate PID), on the same target.
//!
//! In: attitude samples, the yaw stick, heading commands. Out: differential
//! thrust (PWM offset). Pure; the modes in [`super::modes`] call it.

use crate::control::ardusub_yaw::{ArduSubYaw, YawInput};
use crate::control::pi::{Pi, PiConfig};
use crate::control::shaping::TargetShaper;
use crate::model::wrap_pi;
use crate::params::{Param, ParamStore};

/// After the yaw stick returns to centre, the brake runs at least this long
/// before the heading may be captured (ArduSub's 250 ms).
pub const RELATCH_DELAY_US: u64 = 250_000;

/// The heading is captured once the gyro's yaw rate stays below this.
pub const CAPTURE_RATE_RAD_S: f32 = 0.017_453_3;

/// ... for this long.
pub const CAPTURE_QUIET_US: u64 = 200_000;

/// The heading is captured at the latest this long after release.
pub const BRAKE_TIMEOUT_US: u64 = 3_000_000;

/// STABILIZE's brake after a stick release: a zero-rate PI loop on the gyro.
#[derive(Debug, Clone)]
struct Brake {
    /// Board time of the release.
    since_us: u64,
    /// Board time since which the rate has been below [`CAPTURE_RATE_RAD_S`].
    quiet_since_us: Option<u64>,
    /// The rate loop.
    pi: Pi,
    /// The heading loop's settings at the release (for its preload at capture).
    heading: PiConfig,
}

/// The brake's rate loop from the parameters (YAW_BRK_P, YAW_BRK_I).
pub fn brake_config(p: &ParamStore) -> PiConfig {
    PiConfig {
        kp: p.value(Param::YAW_BRK_P),
        ki: p.value(Param::YAW_BRK_I),
        imax_pwm: p.value(Param::THR_LIMIT),
        limit_pwm: p.value(Param::THR_LIMIT),
    }
}

/// The yaw stick as STABILIZE reads it.
#[derive(Debug, Clone, Copy)]
pub struct StickInput {
    /// Stick, -1..1.
    pub stick: f32,
    /// Dead zone, fraction of full deflection.
    pub dead_zone: f32,
    /// Rate commanded by full stick, rad/s.
    pub rate_max_rad_s: f32,
}

/// Heading hold's state.
#[derive(Debug, Clone, Default)]
pub struct HeadingHold {
    /// Heading being held, rad, wrapped to (-pi, pi].
    pub target_rad: f32,
    /// GUIDED: signed angle still to turn and the rate to turn it at.
    pub(super) slew: Option<(f32, f32)>,
    /// STABILIZE: the yaw stick was outside the dead zone at the last cycle.
    stick_active: bool,
    /// STABILIZE: braking after the stick returned to centre.
    brake: Option<Brake>,
    /// The controller.
    pub pi: Pi,
    /// The PI's shaping of a commanded target (YAW_INPUT_TC).
    shaper: TargetShaper,
    /// ArduSub's cascade (YAW_CTRL 1).
    pub ardusub: ArduSubYaw,
    /// The cascade flew the last cycle (to hand over bumplessly when
    /// YAW_CTRL changes in flight).
    cascade_active: bool,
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
        self.brake = None;
        self.ardusub.hold(yaw_rad);
        self.shaper.snap(self.target_rad);
    }

    /// The target the PI steers to this cycle (the commanded one through
    /// YAW_INPUT_TC's shaping), rad.
    pub fn shaped_target_rad(&self) -> f32 {
        if self.cascade_active {
            self.target_rad
        } else {
            self.shaper.output_rad()
        }
    }

    /// Clears both controllers' integrators (arming, disarmed cycles).
    pub fn reset_controllers(&mut self) {
        self.pi.reset();
        self.ardusub.reset(self.target_rad);
    }

    /// Hands over between the PI and the cascade when YAW_CTRL changed:
    /// the new one continues from the old one's output.
    fn select(&mut self, params: &ParamStore) -> bool {
        let cascade = super::gains::cascade_selected(params);
        if cascade != self.cascade_active {
            if cascade {
                self.finish_release();
                let out = self.pi.last().output_pwm;
                let cfg = super::gains::ardusub_yaw(params);
                self.ardusub.engage(self.target_rad, out, &cfg);
            } else {
                let out = self.ardusub.output_pwm();
                self.pi.preload(out, &pi_config(params));
                // The PI starts on the heading the cascade held, unshaped.
                self.shaper.snap(self.target_rad);
            }
            self.cascade_active = cascade;
        }
        cascade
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
        params: &ParamStore,
    ) {
        if from_requires_attitude {
            return;
        }
        if let Some((_, yaw)) = yaw_now {
            self.latch(yaw);
        }
        let applied = if armed { applied_yaw_pwm } else { 0.0 };
        self.pi.preload(applied, cfg);
        self.ardusub
            .engage(self.target_rad, applied, &super::gains::ardusub_yaw(params));
        self.cascade_active = super::gains::cascade_selected(params);
        self.last_sample_us = yaw_now.map(|(t, _)| t);
    }

    /// STABILIZE: outside the dead zone the yaw stick turns the target at up
    /// to `rate_max_rad_s`. Back in it, a zero-rate loop brakes the vehicle
    /// (preloaded with the heading loop's last output, so without a jump)
    /// and the heading is captured once it has stopped; the output while
    /// braking is returned (None: the heading loop runs, [`Self::control`]).
    pub fn steer(
        &mut self,
        input: StickInput,
        sample_us: u64,
        yaw_rad: f32,
        yaw_rate_rad_s: f32,
        dt_s: f32,
        params: &ParamStore,
    ) -> Option<f32> {
        let StickInput {
            stick,
            dead_zone,
            rate_max_rad_s,
        } = input;
        if self.select(params) {
            // ArduSub's STABILIZE: the stick is a rate request, and the
            // cascade runs its own release rule.
            let request = if stick.abs() > dead_zone {
                let s = (stick.abs() - dead_zone) / (1.0 - dead_zone).max(1e-3) * stick.signum();
                YawInput::Rate(s * rate_max_rad_s)
            } else {
                if !self.ardusub.releasing() {
                    self.ardusub.held_rad = self.target_rad;
                }
                YawInput::Hold
            };
            self.stick_active = matches!(request, YawInput::Rate(_));
            let cfg = super::gains::ardusub_yaw(params);
            let out = self
                .ardusub
                .update(request, yaw_rad, yaw_rate_rad_s, dt_s, &cfg);
            self.target_rad = self.ardusub.held_rad;
            return Some(out);
        }
        if stick.abs() > dead_zone {
            let s = (stick.abs() - dead_zone) / (1.0 - dead_zone).max(1e-3) * stick.signum();
            if !self.stick_active || self.brake.is_some() {
                // Steering starts from where the vehicle is.
                self.finish_release();
                self.target_rad = wrap_pi(yaw_rad);
            }
            self.target_rad = wrap_pi(self.target_rad + s * rate_max_rad_s * dt_s);
            self.shaper.snap(self.target_rad);
            self.stick_active = true;
            return None;
        }
        if self.stick_active {
            self.stick_active = false;
            let cfg = brake_config(params);
            let mut pi = Pi::new();
            pi.preload(self.pi.last().output_pwm, &cfg);
            self.brake = Some(Brake {
                since_us: sample_us,
                quiet_since_us: None,
                pi,
                heading: pi_config(params),
            });
        }
        let b = self.brake.as_mut()?;
        self.target_rad = wrap_pi(yaw_rad);
        self.shaper.snap(self.target_rad);
        let out =
            b.pi.update_error(-yaw_rate_rad_s, dt_s, &brake_config(params));
        if !yaw_rate_rad_s.is_finite() || yaw_rate_rad_s.abs() >= CAPTURE_RATE_RAD_S {
            b.quiet_since_us = None;
        } else if b.quiet_since_us.is_none() {
            b.quiet_since_us = Some(sample_us);
        }
        let since = sample_us.saturating_sub(b.since_us);
        let quiet = b
            .quiet_since_us
            .is_some_and(|q| sample_us.saturating_sub(q) >= CAPTURE_QUIET_US);
        if (since >= RELATCH_DELAY_US && quiet) || since >= BRAKE_TIMEOUT_US {
            self.finish_release();
        }
        Some(out)
    }

    /// The heading controller's last P, I and D terms, PWM (PID_TUNING):
    /// the cascade's rate PID when it flies, else the PI's (no D).
    pub fn terms_pwm(&self) -> (f32, f32, f32) {
        if self.cascade_active {
            self.ardusub.terms_pwm()
        } else {
            let t = self.pi.last();
            (t.p_pwm, t.i_pwm, 0.0)
        }
    }

    /// Whether STABILIZE is braking after a stick release (with the
    /// cascade: in its 250 ms of zero rate).
    pub fn braking(&self) -> bool {
        self.brake.is_some() || (self.cascade_active && self.ardusub.releasing())
    }

    /// Ends a brake (on capture, or when STABILIZE is left): the heading
    /// loop takes over at the current target with the brake's thrust.
    pub fn finish_release(&mut self) {
        if let Some(b) = self.brake.take() {
            self.pi.preload(b.pi.last().output_pwm, &b.heading);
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

    /// The controller's differential thrust towards the target, PWM (the
    /// gyro's yaw rate feeds the cascade's rate loop; the PI ignores it).
    pub fn control(
        &mut self,
        yaw_rad: f32,
        yaw_rate_rad_s: f32,
        dt_s: f32,
        params: &ParamStore,
    ) -> f32 {
        if self.select(params) {
            if !self.ardusub.releasing() {
                self.ardusub.held_rad = self.target_rad;
            }
            let cfg = super::gains::ardusub_yaw(params);
            let out = self
                .ardusub
                .update(YawInput::Hold, yaw_rad, yaw_rate_rad_s, dt_s, &cfg);
            self.target_rad = self.ardusub.held_rad;
            return out;
        }
        let tc_s = params.value(Param::YAW_INPUT_TC);
        let target = self.shaper.follow(self.target_rad, dt_s, tc_s);
        self.pi.update(target, yaw_rad, dt_s, &pi_config(params))
    }
}
