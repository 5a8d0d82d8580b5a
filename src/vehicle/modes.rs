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
}

impl Mode {
    /// Every mode rovpilot implements, in AVAILABLE_MODES order.
    pub const ALL: &'static [Mode] = &[Mode::Manual];

    /// ArduSub's number for the mode (HEARTBEAT.custom_mode).
    pub fn number(self) -> u32 {
        match self {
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
        assert_eq!(Mode::Manual.number(), 19);
        assert_eq!(Mode::Manual.name(), "MANUAL");
        assert_eq!(Mode::from_number(19), Some(Mode::Manual));
        assert_eq!(Mode::from_number(3), None);
        assert_eq!(name_of(0), Some("STABILIZE"));
    }
}
