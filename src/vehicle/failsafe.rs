//! Failsafes, checked on every tick, with ArduSub's parameters and meanings:
//!
//! - GCS: no ground-station HEARTBEAT for FS_GCS_TIMEOUT while armed, once
//!   one was seen: FS_GCS_ENABLE says what to do (warn, disarm, hold heading
//!   in STABILIZE, surface).
//! - Pilot: no MANUAL_CONTROL (or RC override) for FS_PILOT_TIMEOUT while
//!   armed in MANUAL or STABILIZE: controls go neutral (always), then
//!   FS_PILOT_INPUT says what else (warn, disarm).
//! - Board: no attitude sample for BRD_TIMEOUT_MS: heading hold gives way to
//!   MANUAL with neutral thrust; SYS_STATUS shows the sensors unhealthy. When
//!   samples return the vehicle is usable again at once.
//!
//! Each failsafe acts once when it trips and says so; a STATUSTEXT tells the
//! pilot when the cause has cleared.

use crate::params::Param;
use mavlink::dialects::ardupilotmega::MavSeverity;

use super::modes::Mode;
use super::Vehicle;

/// Which failsafes are tripped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FailsafeState {
    pub gcs: bool,
    pub pilot: bool,
    pub board: bool,
}

impl Vehicle {
    /// Which failsafes are tripped now.
    pub fn failsafes(&self) -> FailsafeState {
        self.fs
    }

    pub(super) fn gcs_heartbeat(&mut self, now_us: u64) {
        self.last_gcs_heartbeat_us = Some(now_us);
        if self.fs.gcs {
            self.fs.gcs = false;
            self.status_text(MavSeverity::MAV_SEVERITY_INFO, "GCS failsafe cleared");
        }
    }

    pub(super) fn check_failsafes(&mut self, now_us: u64) {
        self.check_board(now_us);
        self.check_gcs(now_us);
        self.check_pilot(now_us);
    }

    fn check_board(&mut self, now_us: u64) {
        let fresh = self.attitude_fresh(now_us);
        if !fresh && !self.fs.board && self.last_sample_us.is_some() {
            self.fs.board = true;
            if self.mode.holds_heading() {
                self.enter_manual();
                self.status_text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Board silent: heading hold off, MANUAL, neutral",
                );
            } else {
                self.status_text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Board silent: no attitude",
                );
            }
        } else if fresh && self.fs.board {
            self.fs.board = false;
            self.status_text(MavSeverity::MAV_SEVERITY_INFO, "Board back: attitude OK");
        }
    }

    fn check_gcs(&mut self, now_us: u64) {
        let action = self.params.value(Param::FS_GCS_ENABLE) as u8;
        let timeout_us = (self.params.value(Param::FS_GCS_TIMEOUT) * 1e6) as u64;
        let Some(last) = self.last_gcs_heartbeat_us else {
            return;
        };
        if self.fs.gcs || !self.armed || action == 0 || now_us.saturating_sub(last) <= timeout_us {
            return;
        }
        self.fs.gcs = true;
        match action {
            1 => self.status_text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "GCS failsafe: no heartbeat",
            ),
            2 => {
                self.status_text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "GCS failsafe: disarming",
                );
                self.set_armed(false, true, now_us);
            }
            3 | 4 => {
                let (m, text) = if action == 3 {
                    (Mode::STABILIZE, "GCS failsafe: holding heading")
                } else {
                    (Mode::SURFACE, "GCS failsafe: surfacing")
                };
                self.status_text(MavSeverity::MAV_SEVERITY_CRITICAL, text);
                if !self.attitude_fresh(now_us) || self.enter_mode(m).is_err() {
                    self.set_armed(false, true, now_us);
                }
            }
            _ => {}
        }
    }

    fn check_pilot(&mut self, now_us: u64) {
        let timeout_us = (self.params.value(Param::FS_PILOT_TIMEOUT) * 1e6) as u64;
        let since = match (self.last_pilot_us, self.armed_at_us) {
            (Some(a), Some(b)) => a.max(b),
            (a, b) => a.or(b).unwrap_or(0),
        };
        let lost =
            self.armed && self.mode.uses_pilot() && now_us.saturating_sub(since) > timeout_us;
        if lost && !self.fs.pilot {
            self.fs.pilot = true;
            match self.params.value(Param::FS_PILOT_INPUT) as u8 {
                1 => self.status_text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "Pilot input lost: neutral",
                ),
                2 => {
                    self.status_text(
                        MavSeverity::MAV_SEVERITY_CRITICAL,
                        "Pilot input lost: disarming",
                    );
                    self.set_armed(false, true, now_us);
                }
                _ => {}
            }
        } else if !lost && self.fs.pilot && self.pilot_fresh(now_us) {
            self.fs.pilot = false;
            self.status_text(MavSeverity::MAV_SEVERITY_INFO, "Pilot input back");
        }
    }
}
