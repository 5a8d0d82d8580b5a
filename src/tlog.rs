//! `.tlog` files: each frame preceded by an 8-byte big-endian timestamp in
//! microseconds since the Unix epoch, the format MAVProxy, pymavlink and
//! MAVExplorer read and write.
//!
//! The writer takes frames from the hub and appends them; the reader turns a
//! file (ours or another tool's) back into timestamped frames, skipping bytes
//! it cannot make sense of.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::mav::{Frame, Splitter};

/// Errors of the tlog reader and writer.
#[derive(Debug, thiserror::Error)]
pub enum TlogError {
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
}

/// Appends frames to a `.tlog` file, buffered; flushed by [`TlogWriter::flush`]
/// and on drop, closed whole by [`TlogWriter::finish`].
pub struct TlogWriter {
    /// Where the file lives, for error messages.
    path: PathBuf,
    /// Buffered file handle.
    out: BufWriter<File>,
}

impl TlogWriter {
    /// Creates `DIR/rovpilot-YYYYmmdd-HHMMSS.tlog` style names are the caller's
    /// choice; this opens exactly `path`.
    pub fn create(path: &Path) -> Result<TlogWriter, TlogError> {
        let file = File::create(path).map_err(|e| TlogError::Io {
            path: path.to_path_buf(),
            err: e,
        })?;
        Ok(TlogWriter {
            path: path.to_path_buf(),
            out: BufWriter::with_capacity(64 * 1024, file),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records one frame at `unix_us`.
    pub fn write(&mut self, unix_us: u64, frame: &Frame) -> Result<(), TlogError> {
        // One write per record: the buffer never lets half a record out.
        let mut record = [0u8; 8 + 280];
        let bytes = frame.bytes();
        let n = 8 + bytes.len().min(280);
        record[..8].copy_from_slice(&unix_us.to_be_bytes());
        record[8..n].copy_from_slice(&bytes[..n - 8]);
        self.out.write_all(&record[..n]).map_err(|e| TlogError::Io {
            path: self.path.clone(),
            err: e,
        })
    }

    pub fn flush(&mut self) -> Result<(), TlogError> {
        self.out.flush().map_err(|e| TlogError::Io {
            path: self.path.clone(),
            err: e,
        })
    }

    /// Flushes, syncs the file to disk, and closes it: the recording ends
    /// with a whole record.
    pub fn finish(mut self) -> Result<(), TlogError> {
        self.flush()?;
        self.out.get_ref().sync_data().map_err(|e| TlogError::Io {
            path: self.path.clone(),
            err: e,
        })
    }
}

/// Reads every frame of a `.tlog` with its timestamp.
///
/// Each record is a timestamp followed by one frame; where a record is damaged
/// the reader resynchronises on the next frame that passes its CRC and takes the
/// 8 bytes before it as its timestamp.
pub fn read(path: &Path) -> Result<Vec<(u64, Frame)>, TlogError> {
    let bytes = std::fs::read(path).map_err(|e| TlogError::Io {
        path: path.to_path_buf(),
        err: e,
    })?;
    Ok(parse(&bytes))
}

/// Parses tlog bytes; see [`read`].
pub fn parse(bytes: &[u8]) -> Vec<(u64, Frame)> {
    let mut out = Vec::new();
    for_each(bytes, |t, f| out.push((t, f)));
    out
}

/// Hands each frame of tlog bytes, with its timestamp, to `f` in order,
/// without keeping them (see [`read`] for damaged records).
pub fn for_each(bytes: &[u8], mut f: impl FnMut(u64, Frame)) {
    let mut pos = 0usize;
    while pos + 8 < bytes.len() {
        let ts = u64::from_be_bytes(bytes[pos..pos + 8].try_into().unwrap_or([0; 8]));
        match Splitter::frame_at(&bytes[pos + 8..]) {
            Some(fr) => {
                pos += 8 + fr.bytes().len();
                f(ts, fr);
            }
            None => pos += 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::Encoder;
    use mavlink::dialects::ardupilotmega::*;

    #[test]
    fn writes_and_reads_back_the_same_frames() {
        let path = std::env::temp_dir().join(format!("rovpilot-tlog-{}.tlog", std::process::id()));
        let mut enc = Encoder::new(1, 1);
        let frames: Vec<Frame> = (0..5)
            .map(|i| {
                enc.encode(&MavMessage::ATTITUDE(ATTITUDE_DATA {
                    time_boot_ms: i,
                    yaw: i as f32 * 0.1,
                    ..Default::default()
                }))
            })
            .collect();
        {
            let mut w = TlogWriter::create(&path).unwrap();
            for (i, f) in frames.iter().enumerate() {
                w.write(1_700_000_000_000_000 + i as u64, f).unwrap();
            }
        }
        let back = read(&path).unwrap();
        assert_eq!(back.len(), 5);
        for (i, (ts, f)) in back.iter().enumerate() {
            assert_eq!(*ts, 1_700_000_000_000_000 + i as u64);
            assert_eq!(f.bytes(), frames[i].bytes());
        }
        std::fs::remove_file(path).ok();
    }

    #[test]
    fn damaged_record_skips_to_the_next_good_one() {
        let mut enc = Encoder::new(1, 1);
        let f = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        let mut bytes = Vec::new();
        bytes.extend_from_slice(&1u64.to_be_bytes());
        bytes.extend_from_slice(&f.bytes()[..6]);
        bytes.extend_from_slice(&2u64.to_be_bytes());
        bytes.extend_from_slice(f.bytes());
        let back = parse(&bytes);
        assert_eq!(back.len(), 1);
        assert_eq!(back[0].0, 2);
    }
}
