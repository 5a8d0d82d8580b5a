//! The parameter groups of the vehicle's PI loops: which parameters hold
//! each loop's gains and limits. Every loop runs the one controller of
//! [`crate::control::Pi`]; a new loop is a new group here. Also the
//! settings of ArduSub's cascade (YAW_CTRL 1, [`ardusub_yaw`]).
//!
//! In: the live [`ParamStore`] (values already range-checked when set).
//! Out: the [`PiConfig`] a loop steps with this cycle.

use crate::control::ardusub_yaw::YawConfig;
use crate::control::PiConfig;
use crate::params::{Param, ParamStore};

/// The parameters of one PI loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PiParams {
    pub kp: Param,
    pub ki: Param,
    pub imax: Param,
    pub limit: Param,
}

impl PiParams {
    /// The loop's settings as the parameters hold them now.
    pub fn config(&self, p: &ParamStore) -> PiConfig {
        PiConfig {
            kp: p.value(self.kp),
            ki: p.value(self.ki),
            imax_pwm: p.value(self.imax),
            limit_pwm: p.value(self.limit),
        }
    }
}

/// The heading hold of STABILIZE and GUIDED (the paper's PI): PWM per rad.
pub const HEADING: PiParams = PiParams {
    kp: Param::YAW_KP,
    ki: Param::YAW_KI,
    imax: Param::YAW_IMAX,
    limit: Param::THR_LIMIT,
};

/// ACRO's yaw rate loop (ArduSub's ATC_RAT_YAW_*): PWM per rad/s.
pub const ACRO_RATE: PiParams = PiParams {
    kp: Param::ATC_RAT_YAW_P,
    ki: Param::ATC_RAT_YAW_I,
    imax: Param::ATC_RAT_YAW_IMAX,
    limit: Param::THR_LIMIT,
};

/// Whether the heading modes fly ArduSub's cascade (YAW_CTRL 1) rather
/// than the paper's PI.
pub fn cascade_selected(p: &ParamStore) -> bool {
    p.value(Param::YAW_CTRL) == 1.0
}

/// ArduSub's cascade as the parameters hold it now: ATC_ANG_YAW_P, the
/// ATC_RAT_YAW_* rate PID (PWM units, as ACRO's), ATC_INPUT_TC,
/// ATC_ACCEL_Y_MAX (cdeg/s/s to rad/s/s), ATC_RATE_Y_MAX (deg/s to rad/s),
/// ATC_SLEW_YAW (cdeg/s to rad/s)
/// and THR_LIMIT as the output limit.
pub fn ardusub_yaw(p: &ParamStore) -> YawConfig {
    YawConfig {
        ang_p: p.value(Param::ATC_ANG_YAW_P),
        rate_p_pwm: p.value(Param::ATC_RAT_YAW_P),
        rate_i_pwm: p.value(Param::ATC_RAT_YAW_I),
        rate_d_pwm: p.value(Param::ATC_RAT_YAW_D),
        imax_pwm: p.value(Param::ATC_RAT_YAW_IMAX),
        fltt_hz: p.value(Param::ATC_RAT_YAW_FLTT),
        flte_hz: p.value(Param::ATC_RAT_YAW_FLTE),
        fltd_hz: p.value(Param::ATC_RAT_YAW_FLTD),
        limit_pwm: p.value(Param::THR_LIMIT),
        input_tc_s: p.value(Param::ATC_INPUT_TC),
        accel_max_rad_s2: (p.value(Param::ATC_ACCEL_Y_MAX) / 100.0).to_radians(),
        rate_max_rad_s: p.value(Param::ATC_RATE_Y_MAX).to_radians(),
        slew_yaw_rad_s: (p.value(Param::ATC_SLEW_YAW) / 100.0).to_radians(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_read_their_own_parameters() {
        let mut p = ParamStore::default();
        p.set("YAW_KP", 123.0).unwrap();
        p.set("ATC_RAT_YAW_I", 456.0).unwrap();
        assert_eq!(HEADING.config(&p).kp, 123.0);
        assert_eq!(ACRO_RATE.config(&p).ki, 456.0);
        assert_eq!(HEADING.config(&p).limit_pwm, p.value(Param::THR_LIMIT));
        assert!(!cascade_selected(&p));
        p.set("YAW_CTRL", 1.0).unwrap();
        assert!(cascade_selected(&p));
        let c = ardusub_yaw(&p);
        assert_eq!((c.ang_p, c.rate_i_pwm, c.input_tc_s), (6.0, 456.0, 0.15));
        assert!((c.accel_max_rad_s2 - 1100f32.to_radians()).abs() < 1e-4);
        assert_eq!(
            ACRO_RATE.config(&p).imax_pwm,
            p.value(Param::ATC_RAT_YAW_IMAX)
        );
    }
}
