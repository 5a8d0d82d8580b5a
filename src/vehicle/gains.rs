//! The parameter groups of the vehicle's PI loops: which parameters hold
//! each loop's gains and limits. Every loop runs the one controller of
//! [`crate::control::Pi`]; a new loop is a new group here.
//!
//! In: the live [`ParamStore`] (values already range-checked when set).
//! Out: the [`PiConfig`] a loop steps with this cycle.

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
        assert_eq!(
            ACRO_RATE.config(&p).imax_pwm,
            p.value(Param::ATC_RAT_YAW_IMAX)
        );
    }
}
