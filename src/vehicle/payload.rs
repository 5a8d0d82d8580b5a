//! The vehicle's payload and the board's voice: the turbidity the board
//! measures (its NAMED_VALUE_INT `TURB_MV`, once a second) published from
//! the vehicle's own component as NAMED_VALUE_FLOAT `TURB_V` (volts) and
//! `TURB_NTU` (through the calibration TURB_NTU_A2/A1/A0), at most once a
//! second, and the board's STATUSTEXTs relayed to ground stations with a
//! `board: ` prefix and their own severity, and the cause of each board
//! boot (its NAMED_VALUE_INT `RST_CAUS`) told as `board rebooted: watchdog`.
//!
//! In: decoded board frames, with the daemon's time. Out: messages queued
//! on the vehicle's output (so the hub records them in the `.tlog` and
//! routes them like the rest of the telemetry).

use mavlink::dialects::ardupilotmega::*;

use super::Vehicle;
use crate::params::{Param, ParamStore};

/// Shortest time between two turbidity reports, us (the board's 1 Hz, with
/// room for its jitter).
const MIN_REPORT_US: u64 = 900_000;

/// The latest turbidity reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turbidity {
    pub volts: f32,
    pub ntu: f32,
    /// Daemon time of the reading, us.
    pub at_us: u64,
}

/// What the payload side keeps between readings.
#[derive(Debug, Default)]
pub struct Payload {
    pub turbidity: Option<Turbidity>,
    last_report_us: Option<u64>,
}

/// NTU from the sensor's volts through the calibration parameters; never
/// below 0 (the curve turns down past its range).
pub fn ntu(volts: f32, p: &ParamStore) -> f32 {
    let (a2, a1, a0) = (
        p.value(Param::TURB_NTU_A2),
        p.value(Param::TURB_NTU_A1),
        p.value(Param::TURB_NTU_A0),
    );
    let n = a2 * volts * volts + a1 * volts + a0;
    if n.is_finite() {
        n.max(0.0)
    } else {
        0.0
    }
}

impl Vehicle {
    /// A NAMED_VALUE_INT from the board: `TURB_MV` is the turbidity sensor,
    /// `RST_CAUS` the cause of its last reset (sent once, at boot); the rest
    /// are the board's timing figures, left to the log.
    pub(super) fn on_board_named_int(&mut self, n: &NAMED_VALUE_INT_DATA, now_us: u64) {
        let name = n.name.to_str().unwrap_or("");
        if name == "RST_CAUS" {
            let (cause, severity) = reset_cause(n.value);
            self.status_text(severity, &format!("board rebooted: {cause}"));
            return;
        }
        if name != "TURB_MV" {
            return;
        }
        let volts = n.value as f32 / 1000.0;
        let t = Turbidity {
            volts,
            ntu: ntu(volts, &self.params),
            at_us: now_us,
        };
        self.payload.turbidity = Some(t);
        if self
            .payload
            .last_report_us
            .is_some_and(|last| now_us.saturating_sub(last) < MIN_REPORT_US)
        {
            return;
        }
        self.payload.last_report_us = Some(now_us);
        let time_boot_ms = (now_us / 1000) as u32;
        for (name, value) in [("TURB_V", t.volts), ("TURB_NTU", t.ntu)] {
            self.send(&MavMessage::NAMED_VALUE_FLOAT(NAMED_VALUE_FLOAT_DATA {
                time_boot_ms,
                name: name.into(),
                value,
            }));
        }
    }

    /// A STATUSTEXT from the board, passed on as the vehicle's own with a
    /// prefix (ground stations see one vehicle).
    pub(super) fn relay_board_text(&mut self, t: &STATUSTEXT_DATA) {
        let text = crate::mav::text_until_nul(&t.text[..]);
        self.status_text(t.severity, &format!("board: {text}"));
    }
}

/// The board's reset cause (`ResetCause` in `firmware/rovboard/safety.h`)
/// and how loudly to tell it: a watchdog or a brown-out is a fault.
pub fn reset_cause(code: i32) -> (&'static str, MavSeverity) {
    use MavSeverity::*;
    match code {
        1 => ("power-on", MAV_SEVERITY_INFO),
        2 => ("external reset", MAV_SEVERITY_INFO),
        3 => ("brown-out", MAV_SEVERITY_CRITICAL),
        4 => ("watchdog", MAV_SEVERITY_CRITICAL),
        5 => ("external reset or brown-out", MAV_SEVERITY_WARNING),
        6 => ("JTAG", MAV_SEVERITY_INFO),
        _ => ("cause unknown", MAV_SEVERITY_WARNING),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_curve_is_dfrobots() {
        let p = ParamStore::default();
        // SEN0189: about 3000 NTU at 2.5 V, clear water (about 0) at 4.2 V.
        assert!((ntu(2.5, &p) - 3000.0).abs() < 1.0, "{}", ntu(2.5, &p));
        assert!(ntu(4.2, &p) < 2.0);
        assert_eq!(ntu(4.5, &p), 0.0, "past the curve: 0, not negative");
        assert_eq!(ntu(f32::NAN, &p), 0.0);
    }
}
