//! Flight modes with ArduSub's numbers, so every ground station names them.
//!
//! Only the modes rovpilot implements can be entered; any other number is
//! refused and the vehicle stays where it is.

/// ArduSub's mode table (custom_mode values), all of it, for naming.
pub const ARDUSUB_MODES: &[(u32, &str)] = &[
    (0, "STABILIZE"),
    (1, "ACRO"),
    (2, "ALT_HOLD"),
    (3, "AUTO"),
    (4, "GUIDED"),
    (7, "CIRCLE"),
    (9, "SURFACE"),
    (16, "POSHOLD"),
    (19, "MANUAL"),
    (20, "MOTOR_DETECT"),
    (21, "SURFTRAK"),
];

/// A mode rovpilot can fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Pilot passthrough: MANUAL_CONTROL drives the thrusters directly.
    Manual,
    /// Heading hold; the yaw stick commands a yaw rate, surge passes through.
    Stabilize,
    /// Heading set by a script (MAV_CMD_CONDITION_YAW, SET_ATTITUDE_TARGET).
    Guided,
    /// Vertical thruster up at SURF_PWM, heading held.
    Surface,
}

impl Mode {
    /// Every mode rovpilot implements, in AVAILABLE_MODES order.
    pub const ALL: &'static [Mode] = &[Mode::Manual, Mode::Stabilize, Mode::Guided, Mode::Surface];

    /// ArduSub's number for the mode (HEARTBEAT.custom_mode).
    pub fn number(self) -> u32 {
        match self {
            Mode::Stabilize => 0,
            Mode::Guided => 4,
            Mode::Surface => 9,
            Mode::Manual => 19,
        }
    }

    pub fn name(self) -> &'static str {
        name_of(self.number()).unwrap_or("?")
    }

    /// The implemented mode with this number, if any.
    pub fn from_number(n: u32) -> Option<Mode> {
        Mode::ALL.iter().copied().find(|m| m.number() == n)
    }

    /// Whether the mode closes a loop on the heading (and so needs attitude).
    pub fn holds_heading(self) -> bool {
        !matches!(self, Mode::Manual)
    }

    /// Whether the pilot's sticks drive the mode (pilot-input failsafe applies).
    pub fn uses_pilot(self) -> bool {
        matches!(self, Mode::Manual | Mode::Stabilize)
    }
}

/// ArduSub's name for a mode number, implemented or not.
pub fn name_of(n: u32) -> Option<&'static str> {
    ARDUSUB_MODES.iter().find(|(k, _)| *k == n).map(|(_, v)| *v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_match_ardusub() {
        for (m, n, name) in [
            (Mode::Manual, 19, "MANUAL"),
            (Mode::Stabilize, 0, "STABILIZE"),
            (Mode::Guided, 4, "GUIDED"),
            (Mode::Surface, 9, "SURFACE"),
        ] {
            assert_eq!((m.number(), m.name()), (n, name));
            assert_eq!(Mode::from_number(n), Some(m));
        }
        assert_eq!(Mode::from_number(3), None);
        assert_eq!(name_of(2), Some("ALT_HOLD"));
    }
}
