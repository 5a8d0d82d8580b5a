//! The PARAM protocol as ArduPilot speaks it: REQUEST_LIST, REQUEST_READ (by
//! name or index), SET with an echo that is sent only once the new value is on
//! disk, and a refused value echoed unchanged with a STATUSTEXT saying why.

use mavlink::dialects::ardupilotmega::*;

use super::{PersistRequest, Vehicle};
use crate::params::{ParamError, ParamStore};

/// A PARAM_SET whose echo waits for its write.
#[derive(Debug, Clone)]
pub struct PendingSet {
    /// The persist request that carries the value.
    pub seq: u64,
    /// Parameter index.
    pub index: usize,
    /// Value before the set, restored if the write fails.
    pub old: f32,
    /// Value set.
    pub new: f32,
}

/// A parameter id from its 16-byte field (NUL-terminated unless 16 long).
pub fn param_name(id: &[u8; 16]) -> String {
    crate::mav::text_until_nul(id).into_owned()
}

impl Vehicle {
    fn param_value(&self, index: usize) -> Option<MavMessage> {
        let (def, value) = self.params.get_index(index)?;
        let mut id = [0u8; 16];
        id[..def.name.len()].copy_from_slice(def.name.as_bytes());
        Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: value,
            param_count: self.params.len() as u16,
            param_index: index as u16,
            param_id: id.into(),
            param_type: def.kind.mav_type(),
        }))
    }

    fn send_param(&mut self, index: usize) {
        if let Some(m) = self.param_value(index) {
            self.send(&m);
        }
    }

    /// PARAM_VALUE of `index` carrying `value` (a value known to be on disk,
    /// which a later set may already have replaced in memory).
    fn send_param_as(&mut self, index: usize, value: f32) {
        if let Some(MavMessage::PARAM_VALUE(mut p)) = self.param_value(index) {
            p.param_value = value;
            self.send(&MavMessage::PARAM_VALUE(p));
        }
    }

    pub(super) fn send_all_params(&mut self) {
        for i in 0..self.params.len() {
            self.send_param(i);
        }
    }

    pub(super) fn handle_param_read(&mut self, r: &PARAM_REQUEST_READ_DATA) {
        let index = if r.param_index >= 0 {
            Some(r.param_index as usize).filter(|i| *i < self.params.len())
        } else {
            ParamStore::index_of(&param_name(&r.param_id))
        };
        match index {
            Some(i) => self.send_param(i),
            None => {
                let what = if r.param_index >= 0 {
                    format!("index {}", r.param_index)
                } else {
                    param_name(&r.param_id)
                };
                self.status_text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    &format!("No parameter {what}"),
                );
            }
        }
    }

    pub(super) fn handle_param_set(&mut self, s: &PARAM_SET_DATA) {
        let name = param_name(&s.param_id);
        let Some(index) = ParamStore::index_of(&name) else {
            // ArduPilot ignores unknown names; we also say so.
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Unknown parameter {name}"),
            );
            return;
        };
        if let Some(why) = self.params_problem.clone() {
            // Writing would overwrite the user's broken file with defaults.
            self.status_text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Param file broken, not saving:",
            );
            self.status_text(MavSeverity::MAV_SEVERITY_WARNING, &why);
            self.send_param(index);
            return;
        }
        let old = self.params.get_index(index).map_or(0.0, |(_, v)| v);
        match self.params.set(&name, s.param_value) {
            Ok((_, false)) => self.send_param(index),
            Ok((_, true)) => self.write_and_echo(&[(index, old, s.param_value)]),
            Err(e) => {
                let text = match &e {
                    ParamError::OutOfRange { min, max, .. } => {
                        format!("{name} must be in {min}..{max}")
                    }
                    ParamError::NotFinite { .. } => format!("{name}: not a finite number"),
                    ParamError::NotInteger { .. } => format!("{name}: must be a whole number"),
                    ParamError::Unknown(_) => format!("Unknown parameter {name}"),
                };
                self.status_text(MavSeverity::MAV_SEVERITY_WARNING, &text);
                self.send_param(index);
            }
        }
    }

    /// Has the store written as it is now, and each change (index, old,
    /// new) echoed once the write lands (undone if it fails): a ground
    /// station's PARAM_SET and the values a calibration found alike.
    pub(super) fn write_and_echo(&mut self, changed: &[(usize, f32, f32)]) {
        if changed.is_empty() {
            return;
        }
        self.persist_seq += 1;
        let seq = self.persist_seq;
        self.persist.push(PersistRequest {
            seq,
            store: self.params.clone(),
        });
        for &(index, old, new) in changed {
            self.pending_sets.push(PendingSet {
                seq,
                index,
                old,
                new,
            });
        }
    }

    /// Reports that the write with number `seq` (and every earlier one) ended.
    /// Sets it carried are echoed; on failure they are undone and the old value
    /// is echoed with a STATUSTEXT.
    pub fn persisted(&mut self, seq: u64, result: Result<(), String>) {
        let (done, keep): (Vec<_>, Vec<_>) =
            self.pending_sets.drain(..).partition(|p| p.seq <= seq);
        self.pending_sets = keep;
        if let Err(e) = &result {
            self.status_text(
                MavSeverity::MAV_SEVERITY_ERROR,
                &format!("Param save failed: {e}"),
            );
        }
        if result.is_err() {
            for p in &done {
                let current = self.params.get_index(p.index).map(|(_, v)| v);
                if current == Some(p.new) {
                    if let Some((def, _)) = self.params.get_index(p.index) {
                        let _ = self.params.set(def.name, p.old);
                    }
                }
            }
            for p in done {
                self.send_param(p.index);
            }
            return;
        }
        // The write holds every set up to `seq`: echo, per parameter, the
        // last of them, which is what is on disk now. A set that arrived
        // while the file was being written is still in memory only; it is
        // echoed when its own write lands, so an echo never claims a value
        // a power cut could lose.
        let mut last: Vec<(usize, f32)> = Vec::new();
        for p in &done {
            match last.iter_mut().find(|(i, _)| *i == p.index) {
                Some(e) => e.1 = p.new,
                None => last.push((p.index, p.new)),
            }
        }
        for (index, value) in last {
            self.send_param_as(index, value);
        }
    }

    /// Number of PARAM_SETs whose write has not finished.
    pub fn pending_param_sets(&self) -> usize {
        self.pending_sets.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_with_and_without_terminator() {
        let mut id = [0u8; 16];
        id[..3].copy_from_slice(b"ABC");
        assert_eq!(param_name(&id), "ABC");
        assert_eq!(param_name(b"SIXTEEN_CHARS_XX"), "SIXTEEN_CHARS_XX");
    }
}
