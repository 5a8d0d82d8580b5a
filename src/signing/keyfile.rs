//! The signing key and the timestamp reservation on disk.
//!
//! A key file holds one line: 64 hex digits (the 32-byte key itself), or a
//! passphrase, whose SHA-256 is the key, as MAVProxy's `signing setup
//! PASSPHRASE` and QGroundControl derive it. The reservation file holds one
//! decimal number: no timestamp at or above it has been used. Both are
//! written to a temporary file, synced, and renamed over the old one, so a
//! power cut leaves the old or the new file, never half of one.

use std::io::Write;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::mav::sign::SecretKey;

/// Why a key or reservation file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum KeyFileError {
    #[error("{path}: {err}")]
    Io { path: PathBuf, err: std::io::Error },
    #[error("{path}:1: empty; expected 64 hex digits or a passphrase")]
    Empty { path: PathBuf },
    #[error("{path}:1: `{text}` is not a timestamp (a decimal number of 10 µs since 2015)")]
    BadTimestamp { path: PathBuf, text: String },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> KeyFileError + '_ {
    move |err| KeyFileError::Io {
        path: path.to_path_buf(),
        err,
    }
}

/// The key a line of text stands for: 64 hex digits are the key itself,
/// anything else is a passphrase. `None` for an empty line.
pub fn parse_key(text: &str) -> Option<SecretKey> {
    let t = text.trim();
    if t.is_empty() {
        return None;
    }
    if t.len() == 64 && t.bytes().all(|b| b.is_ascii_hexdigit()) {
        let mut key = [0u8; 32];
        for (i, k) in key.iter_mut().enumerate() {
            *k = u8::from_str_radix(&t[2 * i..2 * i + 2], 16).ok()?;
        }
        return Some(key);
    }
    let mut key = [0u8; 32];
    key.copy_from_slice(&Sha256::digest(t.as_bytes()));
    Some(key)
}

/// The key as 64 hex digits.
pub fn to_hex(key: &SecretKey) -> String {
    key.iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads a key file; `Ok(None)` when there is none.
pub fn load_key(path: &Path) -> Result<Option<SecretKey>, KeyFileError> {
    match std::fs::read_to_string(path) {
        Ok(text) => {
            let line = text.lines().next().unwrap_or("");
            parse_key(line)
                .map(Some)
                .ok_or_else(|| KeyFileError::Empty {
                    path: path.to_path_buf(),
                })
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io(path)(e)),
    }
}

/// Writes `text` to `path` durably, readable by the owner only.
fn write_atomic(path: &Path, text: &str) -> Result<(), KeyFileError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(d) = dir {
        std::fs::create_dir_all(d).map_err(io(d))?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let mut f = {
        let mut o = std::fs::OpenOptions::new();
        o.write(true).create(true).truncate(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::mode(&mut o, 0o600);
        o.open(&tmp).map_err(io(&tmp))?
    };
    f.write_all(text.as_bytes()).map_err(io(&tmp))?;
    f.sync_all().map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))?;
    if let Some(dir) = dir {
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Stores `key` (as hex), or removes the file for `None`.
pub fn save_key(path: &Path, key: Option<&SecretKey>) -> Result<(), KeyFileError> {
    match key {
        Some(k) => write_atomic(path, &format!("{}\n", to_hex(k))),
        None => match std::fs::remove_file(path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io(path)(e)),
            _ => Ok(()),
        },
    }
}

/// Reads the timestamp reservation; 0 when there is none.
pub fn load_reservation(path: &Path) -> Result<u64, KeyFileError> {
    match std::fs::read_to_string(path) {
        Ok(text) => {
            let t = text.trim();
            t.parse().map_err(|_| KeyFileError::BadTimestamp {
                path: path.to_path_buf(),
                text: t.chars().take(40).collect(),
            })
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(0),
        Err(e) => Err(io(path)(e)),
    }
}

/// Stores the timestamp reservation.
pub fn save_reservation(path: &Path, ticks: u64) -> Result<(), KeyFileError> {
    write_atomic(path, &format!("{ticks}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_keys_and_passphrases() {
        let hex = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";
        let k = parse_key(hex).unwrap();
        assert_eq!(k[1], 0x11);
        assert_eq!(to_hex(&k), hex);
        // MAVProxy: key = sha256(passphrase).
        let p = parse_key("  secret \n").unwrap();
        assert_eq!(
            to_hex(&p),
            "2bb80d537b1da3e38bd30361aa855686bde0eacd7162fef6a25fe97bf527a25b"
        );
        assert!(parse_key("   ").is_none());
    }

    #[test]
    fn files_round_trip_and_report_their_name() {
        let dir = std::env::temp_dir().join(format!("rovpilot-key-{}", std::process::id()));
        // Written into a folder that does not exist yet.
        let _ = std::fs::remove_dir_all(&dir);
        let key_path = dir.join("signing.key");
        assert!(load_key(&key_path).unwrap().is_none());
        save_key(&key_path, Some(&[9u8; 32])).unwrap();
        assert_eq!(load_key(&key_path).unwrap(), Some([9u8; 32]));
        save_key(&key_path, None).unwrap();
        assert!(load_key(&key_path).unwrap().is_none());
        std::fs::write(&key_path, "\n").unwrap();
        let e = load_key(&key_path).unwrap_err().to_string();
        assert!(e.contains("signing.key:1"), "{e}");

        let ts_path = dir.join("signing.timestamp");
        assert_eq!(load_reservation(&ts_path).unwrap(), 0);
        save_reservation(&ts_path, 123_456).unwrap();
        assert_eq!(load_reservation(&ts_path).unwrap(), 123_456);
        std::fs::write(&ts_path, "soon").unwrap();
        let e = load_reservation(&ts_path).unwrap_err().to_string();
        assert!(
            e.contains("signing.timestamp:1") && e.contains("soon"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
