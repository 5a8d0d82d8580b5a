//! Failsafes, checked on every tick, with ArduSub's parameters and meanings:
//!
//! - GCS: no contact from a ground station for FS_GCS_TIMEOUT while armed,
//!   once one was seen: FS_GCS_ENABLE says what to do (warn, disarm, hold
//!   heading in STABILIZE, surface). Contact, as in ArduPilot, is any frame a
//!   station sends us: a GCS HEARTBEAT, MANUAL_CONTROL, RC_CHANNELS_OVERRIDE,
//!   a COMMAND_LONG/INT addressed to us (an accepted arm among them). Unlike
//!   ArduPilot, only a GCS HEARTBEAT starts the watch: a script that never
//!   sends one is never failsafed, as before.
//! - Pilot: no MANUAL_CONTROL (or RC override) for FS_PILOT_TIMEOUT while
//!   armed in MANUAL or STABILIZE: controls go neutral (always), then
//!   FS_PILOT_INPUT says what else (warn, disarm).
//! - Supply: the board's supply voltage (tether feed) below BATT_LOW_VOLT
//!   for BATT_LOW_TIMER: a warning once, and while armed BATT_FS_LOW_ACT
//!   (ArduSub's values: 0 warn only, 2 disarm, 3 surface). It clears when
//!   the voltage has stayed [`LOW_VOLT_HYSTERESIS_V`] above the threshold
//!   for BATT_LOW_TIMER, so a sag under thrust that hovers around the
//!   threshold does not chatter.
//! - Board: no attitude sample for BRD_TIMEOUT_MS: heading hold gives way to
//!   MANUAL with neutral thrust; SYS_STATUS shows the sensors unhealthy. When
//!   samples return the vehicle is usable again at once.
//!
//! Each failsafe acts once when it trips and says so; a STATUSTEXT tells the
//! pilot when the cause has cleared. The pre-arm verdict and the supply's
//! freshness, which SYS_STATUS reports, live here too.

use crate::params::Param;
use mavlink::dialects::ardupilotmega::MavSeverity;

use super::modes::Mode;
use super::Vehicle;

/// A supply report older than this is unknown (the board sends 2 a second).
pub const SUPPLY_STALE_US: u64 = 3_000_000;

/// How far above BATT_LOW_VOLT the supply must come back before the
/// low-voltage failsafe clears, volts.
pub const LOW_VOLT_HYSTERESIS_V: f32 = 0.5;

/// Which failsafes are tripped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FailsafeState {
    pub gcs: bool,
    pub pilot: bool,
    pub board: bool,
    /// The supply voltage is low.
    pub battery: bool,
}

impl Vehicle {
    /// Which failsafes are tripped now.
    pub fn failsafes(&self) -> FailsafeState {
        self.fs
    }

    /// The board's supply voltage, mV, while its reports are recent.
    pub fn supply_mv(&self, now_us: u64) -> Option<u16> {
        self.supply
            .filter(|(_, t)| now_us.saturating_sub(*t) <= SUPPLY_STALE_US)
            .map(|(mv, _)| mv)
    }

    /// Why arming would be refused now (`None`: it would pass). Mirrors
    /// `set_armed`'s checks (a test holds the two together); SYS_STATUS's
    /// pre-arm bit is healthy exactly when this is `None`.
    pub fn prearm_failure(&self, now_us: u64) -> Option<&'static str> {
        if self.params_problem.is_some() {
            return Some("parameter file is broken");
        }
        let needs_attitude =
            self.params.value(Param::ARMING_CHECK) != 0.0 || self.mode.requires_attitude();
        if needs_attitude && !self.attitude_fresh(now_us) {
            return Some("no fresh attitude from the board");
        }
        if self.params.value(Param::ARMING_CHECK) != 0.0 {
            return self.sensor_prearm_failure();
        }
        None
    }

    /// A GCS HEARTBEAT: a station is there, and the failsafe watches it.
    pub(super) fn gcs_heartbeat(&mut self, now_us: u64) {
        self.last_gcs_contact_us.get_or_insert(now_us);
        self.gcs_contact(now_us);
    }

    /// A ground station was heard from (see the module's notes). Before the
    /// first GCS HEARTBEAT this does not start the failsafe's clock, so a
    /// script that only sends commands is not failsafed (as before).
    pub(super) fn gcs_contact(&mut self, now_us: u64) {
        if self.last_gcs_contact_us.is_none() {
            return;
        }
        self.last_gcs_contact_us = Some(now_us);
        if self.fs.gcs {
            self.fs.gcs = false;
            self.status_text(MavSeverity::MAV_SEVERITY_INFO, "GCS failsafe cleared");
        }
    }

    pub(super) fn check_failsafes(&mut self, now_us: u64) {
        self.check_board(now_us);
        self.check_gcs(now_us);
        self.check_pilot(now_us);
        self.check_battery(now_us);
    }

    fn check_battery(&mut self, now_us: u64) {
        let low_v = self.params.value(Param::BATT_LOW_VOLT);
        let timer_us = (self.params.value(Param::BATT_LOW_TIMER) * 1e6) as u64;
        let Some(mv) = self.supply_mv(now_us) else {
            self.supply_low_since_us = None;
            return;
        };
        let v = mv as f32 / 1000.0;
        // Low: below the threshold while fine; not yet back above threshold
        // + hysteresis while tripped. The timer runs while this differs from
        // the latch.
        let low = if self.fs.battery {
            low_v > 0.0 && v < low_v + LOW_VOLT_HYSTERESIS_V
        } else {
            low_v > 0.0 && v < low_v
        };
        if low == self.fs.battery {
            self.supply_low_since_us = None;
            return;
        }
        let since = *self.supply_low_since_us.get_or_insert(now_us);
        if now_us.saturating_sub(since) < timer_us {
            return;
        }
        self.supply_low_since_us = None;
        self.fs.battery = low;
        if !low {
            let text = format!("Supply voltage back: {v:.1} V");
            self.status_text(MavSeverity::MAV_SEVERITY_INFO, &text);
            return;
        }
        let action = self.params.value(Param::BATT_FS_LOW_ACT) as u8;
        let sev = MavSeverity::MAV_SEVERITY_CRITICAL;
        match action {
            2 if self.armed => {
                self.status_text(sev, &format!("Battery failsafe: {v:.1} V, disarming"));
                self.set_armed(false, true, now_us);
            }
            3 if self.armed => {
                self.status_text(sev, &format!("Battery failsafe: {v:.1} V, surfacing"));
                if !self.attitude_fresh(now_us) || self.enter_mode(Mode::SURFACE).is_err() {
                    self.set_armed(false, true, now_us);
                }
            }
            _ => self.status_text(sev, &format!("Battery low: {v:.1} V")),
        }
    }

    fn check_board(&mut self, now_us: u64) {
        let fresh = self.attitude_fresh(now_us);
        if !fresh && !self.fs.board && self.last_sample_us.is_some() {
            self.fs.board = true;
            if self.mode.requires_attitude() {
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
        let Some(last) = self.last_gcs_contact_us else {
            return;
        };
        if self.fs.gcs || !self.armed || action == 0 || now_us.saturating_sub(last) <= timeout_us {
            return;
        }
        self.fs.gcs = true;
        match action {
            1 => self.status_text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "GCS failsafe: no contact",
            ),
            2 => {
                self.status_text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    "GCS failsafe: disarming",
                );
                self.set_armed(false, true, now_us);
            }
            3 | 4 => {
                // Depth hold (ArduSub's 3) holds the heading too; without
                // a depth sensor the heading alone is held.
                let choices: &[(Mode, &str)] = if action == 3 {
                    &[
                        (Mode::ALT_HOLD, "GCS failsafe: holding depth"),
                        (Mode::STABILIZE, "GCS failsafe: holding heading"),
                    ]
                } else {
                    &[(Mode::SURFACE, "GCS failsafe: surfacing")]
                };
                let fresh = self.attitude_fresh(now_us);
                let entered = fresh
                    && choices.iter().any(|(m, text)| {
                        if self.enter_mode(*m).is_ok() {
                            self.status_text(MavSeverity::MAV_SEVERITY_CRITICAL, text);
                            true
                        } else {
                            false
                        }
                    });
                if !entered {
                    self.status_text(
                        MavSeverity::MAV_SEVERITY_CRITICAL,
                        "GCS failsafe: disarming",
                    );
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
