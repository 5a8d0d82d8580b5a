//! The page's logs: the `.tlog`s in the daemon's log folder (`--log`)
//! with their size and duration, one of them as a download, and the series
//! its plot draws (the vehicle's heading and setpoint, and its thruster
//! commands).
//!
//! In: the log folder, a file name from the URL (one name in that folder:
//! anything with `/`, `\` or `..`, or not ending in `.tlog`, is a 400).
//! Out: JSON, or the file's bytes. Files are read on a blocking thread:
//! the daemon's runtime also runs the hub.

use std::io::{Read, Seek, SeekFrom};
use std::path::{Path as FsPath, PathBuf};
use std::sync::Arc;

use axum::body::{Body, Bytes};
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use mavlink::dialects::ardupilotmega::MavMessage;
use serde_json::{json, Value};

use super::WebState;
use crate::logs::Folder;
use crate::mav::{BOARD_COMP_ID, VEHICLE_COMP_ID};
use crate::tlog;

/// Why a log request was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LogError {
    #[error("not recording: the daemon runs with --log off")]
    NoDir,
    #[error("{0:?} is not a log's name (one .tlog file of the log folder)")]
    BadName(String),
    #[error("no log {0:?}")]
    NotFound(String),
    #[error("{0}")]
    Io(String),
}

impl IntoResponse for LogError {
    fn into_response(self) -> Response {
        let code = match self {
            LogError::BadName(_) => StatusCode::BAD_REQUEST,
            LogError::NoDir | LogError::NotFound(_) => StatusCode::NOT_FOUND,
            LogError::Io(_) => StatusCode::INTERNAL_SERVER_ERROR,
        };
        (code, self.to_string()).into_response()
    }
}

/// The path of log `name` in `dir`, if `name` is one file's name there.
pub fn log_path(dir: &FsPath, name: &str) -> Result<PathBuf, LogError> {
    let bad = name.is_empty()
        || name.starts_with('.')
        || name.contains(['/', '\\', '\0'])
        || name.contains("..")
        || !name.ends_with(".tlog");
    if bad {
        return Err(LogError::BadName(name.to_string()));
    }
    let path = dir.join(name);
    if !path.is_file() {
        return Err(LogError::NotFound(name.to_string()));
    }
    Ok(path)
}

/// Bytes read at each end of a log for its first and last timestamps.
const END_BYTES: u64 = 64 * 1024;

/// The first and last record's timestamps (Unix us) of a log, read from its
/// two ends only (a long log is not read whole to be listed).
fn time_span(path: &FsPath, len: u64) -> std::io::Result<Option<(u64, u64)>> {
    let mut f = std::fs::File::open(path)?;
    let mut head = Vec::new();
    (&mut f).take(END_BYTES).read_to_end(&mut head)?;
    let mut first = None;
    tlog::for_each(&head, |t, _| {
        first.get_or_insert(t);
    });
    let mut tail = Vec::new();
    f.seek(SeekFrom::Start(len.saturating_sub(END_BYTES)))?;
    f.take(END_BYTES).read_to_end(&mut tail)?;
    let mut last = None;
    tlog::for_each(&tail, |t, _| last = Some(t));
    Ok(first.zip(last).filter(|(a, b)| b >= a))
}

/// The folder's logs as the MAVLink log protocol lists them
/// ([`crate::logs::Folder`]: `*.tlog` files, ids from 1, oldest first),
/// here newest first, each with its size, start and duration; `current`
/// is the file being written (marked, as the protocol lists it last).
pub fn list_json(dir: &FsPath, current: Option<&FsPath>) -> Result<Value, LogError> {
    let entries = Folder::new(dir.to_path_buf(), current)
        .list()
        .map_err(|e| LogError::Io(e.to_string()))?;
    let mut logs = Vec::new();
    for (i, e) in entries.iter().enumerate().rev() {
        let name = e.name.to_string_lossy().into_owned();
        let span = time_span(&dir.join(&e.name), e.size_bytes.into())
            .ok()
            .flatten();
        logs.push(json!({
            "id": i + 1,
            "name": name,
            "bytes": e.size_bytes,
            "start_unix_s": span.map_or(f64::from(e.time_utc_s), |(a, _)| a as f64 / 1e6),
            "duration_s": span.map(|(a, b)| (b - a) as f64 / 1e6),
            "current": e.current,
        }));
    }
    Ok(json!({ "dir": dir.display().to_string(), "logs": logs }))
}

/// Points per series sent to the page.
const MAX_POINTS: usize = 3000;

/// One plotted series: times from the log's first record, and values.
#[derive(Default)]
struct Series {
    t_s: Vec<f64>,
    v: Vec<Vec<f64>>,
}

impl Series {
    fn push(&mut self, t_s: f64, vals: &[f64]) {
        self.t_s.push(t_s);
        self.v.resize(vals.len().max(self.v.len()), Vec::new());
        for (col, x) in self.v.iter_mut().zip(vals) {
            col.push(*x);
        }
    }

    /// At most [`MAX_POINTS`], evenly taken.
    fn to_json(&self, names: &[&str]) -> Value {
        let stride = self.t_s.len().div_ceil(MAX_POINTS).max(1);
        let pick = |v: &[f64]| v.iter().step_by(stride).copied().collect::<Vec<f64>>();
        let mut o = serde_json::Map::new();
        o.insert("t_s".into(), json!(pick(&self.t_s)));
        for (i, name) in names.iter().enumerate() {
            let col = self.v.get(i).map_or(Vec::new(), |c| pick(c));
            o.insert(name.to_string(), json!(col));
        }
        Value::Object(o)
    }
}

/// The series a log's plot draws, from its records: the vehicle's heading
/// (ATTITUDE of component 1, degrees 0-360), its heading setpoint
/// (NAMED_VALUE_FLOAT `HDG_TGT`, sent while a heading is held), and the
/// thruster commands: the vehicle's RC_CHANNELS_OVERRIDE to its board when
/// the log has them (every control cycle), else its SERVO_OUTPUT_RAW.
/// The vehicle is the first system heard sending ATTITUDE from component 1.
pub fn series_json(records: &[(u64, crate::mav::Frame)]) -> Value {
    let t0 = records.first().map_or(0, |(t, _)| *t);
    let secs = |t: u64| t.saturating_sub(t0) as f64 / 1e6;
    let mut sys = None;
    let mut heading = Series::default();
    let mut target = Series::default();
    let mut cmds = Series::default();
    let mut servos = Series::default();
    for (t, f) in records {
        if f.comp_id() != VEHICLE_COMP_ID || sys.is_some_and(|s| s != f.sys_id()) {
            continue;
        }
        let Ok(m) = f.decode() else { continue };
        match m {
            MavMessage::ATTITUDE(a) => {
                sys = Some(f.sys_id());
                let deg = f64::from(a.yaw).to_degrees().rem_euclid(360.0);
                heading.push(secs(*t), &[deg]);
            }
            MavMessage::NAMED_VALUE_FLOAT(n) if n.name.to_str().ok() == Some("HDG_TGT") => {
                target.push(secs(*t), &[f64::from(n.value)]);
            }
            MavMessage::RC_CHANNELS_OVERRIDE(o) if o.target_component == BOARD_COMP_ID => {
                let ch = [o.chan1_raw, o.chan2_raw, o.chan3_raw].map(f64::from);
                cmds.push(secs(*t), &ch);
            }
            MavMessage::SERVO_OUTPUT_RAW(s) => {
                let ch = [s.servo1_raw, s.servo2_raw, s.servo3_raw].map(f64::from);
                servos.push(secs(*t), &ch);
            }
            _ => {}
        }
    }
    let (source, thrust) = if cmds.t_s.is_empty() {
        ("SERVO_OUTPUT_RAW", &servos)
    } else {
        ("RC_CHANNELS_OVERRIDE", &cmds)
    };
    let end = records.last().map_or(0.0, |(t, _)| secs(*t));
    json!({
        "system": sys,
        "start_unix_s": t0 as f64 / 1e6,
        "duration_s": end,
        "records": records.len(),
        "heading": heading.to_json(&["deg"]),
        "target": target.to_json(&["deg"]),
        "thrusters": {
            "source": source,
            "series": thrust.to_json(&["port_pwm", "starboard_pwm", "vertical_pwm"]),
        },
    })
}

/// The file being written, from the hub's status of the last second (it
/// changes at each arming).
fn recording(st: &WebState) -> Option<PathBuf> {
    let status = st.ctx.status.as_ref()?.borrow().clone();
    let v: Value = serde_json::from_str(&status).ok()?;
    v.get("recording")?.as_str().map(PathBuf::from)
}

fn log_dir(st: &WebState) -> Result<PathBuf, LogError> {
    st.ctx.log_dir.clone().ok_or(LogError::NoDir)
}

/// Runs file work off the runtime.
async fn blocking<T: Send + 'static>(
    f: impl FnOnce() -> Result<T, LogError> + Send + 'static,
) -> Result<T, LogError> {
    tokio::task::spawn_blocking(f)
        .await
        .map_err(|e| LogError::Io(e.to_string()))?
}

/// `GET /api/logs`: `{"dir": null, "logs": []}` when not recording.
pub(super) async fn list(State(st): State<Arc<WebState>>) -> Response {
    let Ok(dir) = log_dir(&st) else {
        return Json(json!({ "dir": null, "logs": [] })).into_response();
    };
    let current = recording(&st);
    match blocking(move || list_json(&dir, current.as_deref())).await {
        Ok(v) => Json(v).into_response(),
        Err(e) => e.into_response(),
    }
}

/// `GET /api/logs/NAME/series`.
pub(super) async fn series(State(st): State<Arc<WebState>>, Path(name): Path<String>) -> Response {
    let read = move || {
        let path = log_path(&log_dir(&st)?, &name)?;
        let records = tlog::read(&path).map_err(|e| LogError::Io(e.to_string()))?;
        Ok(series_json(&records))
    };
    match blocking(read).await {
        Ok(v) => Json(v).into_response(),
        Err(e) => e.into_response(),
    }
}

/// Bytes per chunk of a download.
const CHUNK: usize = 64 * 1024;

/// `GET /api/logs/NAME`: the file, streamed (a long log is not held in
/// memory), as an attachment.
pub(super) async fn download(
    State(st): State<Arc<WebState>>,
    Path(name): Path<String>,
) -> Response {
    let path = match log_dir(&st).and_then(|d| log_path(&d, &name)) {
        Ok(p) => p,
        Err(e) => return e.into_response(),
    };
    let file = match tokio::fs::File::open(&path).await {
        Ok(f) => f,
        Err(e) => return LogError::Io(format!("{name}: {e}")).into_response(),
    };
    let chunks = futures_util::stream::unfold(file, |mut f| async move {
        use tokio::io::AsyncReadExt;
        let mut buf = vec![0u8; CHUNK];
        match f.read(&mut buf).await {
            Ok(0) => None,
            Ok(n) => {
                buf.truncate(n);
                Some((Ok::<Bytes, std::io::Error>(Bytes::from(buf)), f))
            }
            Err(e) => Some((Err(e), f)),
        }
    });
    (
        [
            (header::CONTENT_TYPE, "application/octet-stream".to_string()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{name}\""),
            ),
        ],
        Body::from_stream(chunks),
    )
        .into_response()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mav::Encoder;
    use mavlink::dialects::ardupilotmega::*;

    fn dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("rovpilot-page-logs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// Ten seconds of a vehicle turning, with a ground station's frames and
    /// the board's among them.
    fn flight() -> Vec<(u64, crate::mav::Frame)> {
        let (mut veh, mut board, mut gcs) = (
            Encoder::new(1, VEHICLE_COMP_ID),
            Encoder::new(1, BOARD_COMP_ID),
            Encoder::new(255, 190),
        );
        let t0 = 1_700_000_000_000_000u64;
        let mut out = Vec::new();
        for i in 0..=100u64 {
            let t = t0 + i * 100_000;
            let yaw = -3.0 + i as f32 * 0.05;
            out.push((
                t,
                veh.encode(&MavMessage::ATTITUDE(ATTITUDE_DATA {
                    yaw,
                    ..Default::default()
                })),
            ));
            out.push((
                t,
                board.encode(&MavMessage::ATTITUDE(ATTITUDE_DATA::default())),
            ));
            out.push((
                t,
                gcs.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default())),
            ));
            out.push((
                t,
                veh.encode(&MavMessage::RC_CHANNELS_OVERRIDE(
                    RC_CHANNELS_OVERRIDE_DATA {
                        target_component: BOARD_COMP_ID,
                        chan1_raw: 1500 + i as u16,
                        chan2_raw: 1500 - i as u16,
                        chan3_raw: 1500,
                        ..Default::default()
                    },
                )),
            ));
        }
        out
    }

    #[test]
    fn names_outside_the_folder_are_refused() {
        let d = dir("names");
        std::fs::write(d.join("a.tlog"), b"").unwrap();
        std::fs::write(d.join("notes.txt"), b"").unwrap();
        assert_eq!(log_path(&d, "a.tlog").unwrap(), d.join("a.tlog"));
        for bad in [
            "../etc/passwd",
            "..",
            "a/../a.tlog",
            "/etc/passwd",
            "..\\x.tlog",
            "notes.txt",
            "",
            ".hidden.tlog",
            "x.tlog\0",
        ] {
            assert_eq!(
                log_path(&d, bad),
                Err(LogError::BadName(bad.into())),
                "{bad:?}"
            );
        }
        assert_eq!(
            log_path(&d, "b.tlog"),
            Err(LogError::NotFound("b.tlog".into()))
        );
    }

    #[test]
    fn the_list_gives_size_and_duration_from_the_ends() {
        let d = dir("list");
        let mut w = tlog::TlogWriter::create(&d.join("rovpilot-1.tlog")).unwrap();
        // Long enough that its middle is read by neither end.
        let mut enc = Encoder::new(1, 1);
        let n = 8000u64;
        for i in 0..n {
            let f = enc.encode(&MavMessage::ATTITUDE(ATTITUDE_DATA::default()));
            w.write(1_700_000_000_000_000 + i * 20_000, &f).unwrap();
        }
        w.finish().unwrap();
        std::fs::write(d.join("rovpilot-2.tlog"), b"not a log").unwrap();
        std::fs::write(d.join("other.txt"), b"x").unwrap();
        let v = list_json(&d, Some(&d.join("rovpilot-1.tlog"))).unwrap();
        let logs = v["logs"].as_array().unwrap();
        assert_eq!(logs.len(), 2);
        assert_eq!(logs[0]["current"], false);
        assert_eq!(logs[1]["current"], true, "the file being written");
        assert_eq!(logs[0]["name"], "rovpilot-2.tlog");
        assert_eq!(logs[0]["id"], 2, "LOG_ENTRY's id");
        assert_eq!(logs[0]["duration_s"], Value::Null);
        assert_eq!(logs[1]["name"], "rovpilot-1.tlog");
        assert!(logs[1]["bytes"].as_u64().unwrap() > 2 * END_BYTES);
        let dur = logs[1]["duration_s"].as_f64().unwrap();
        assert!((dur - (n - 1) as f64 * 0.02).abs() < 1e-6, "{dur}");
        assert_eq!(logs[1]["start_unix_s"], 1_700_000_000.0);
    }

    #[test]
    fn the_series_are_the_vehicles_heading_and_commands() {
        let v = series_json(&flight());
        assert_eq!(v["system"], 1);
        let h = &v["heading"];
        assert_eq!(
            h["t_s"].as_array().unwrap().len(),
            101,
            "the board's ATTITUDE is not the vehicle's"
        );
        let first = h["deg"][0].as_f64().unwrap();
        assert!(
            (first - (-3.0f64).to_degrees().rem_euclid(360.0)).abs() < 1e-3,
            "{first}"
        );
        assert_eq!(v["thrusters"]["source"], "RC_CHANNELS_OVERRIDE");
        let s = &v["thrusters"]["series"];
        assert_eq!(s["port_pwm"][100], 1600.0);
        assert_eq!(s["starboard_pwm"][100], 1400.0);
        assert_eq!(s["t_s"][100], 10.0);
        assert_eq!(v["duration_s"], 10.0);
        // Every series is there, empty when the log has none of it.
        assert_eq!(v["target"]["deg"], json!([]));
        assert_eq!(series_json(&[])["heading"]["t_s"], json!([]));
        assert_eq!(
            series_json(&[])["thrusters"]["series"]["vertical_pwm"],
            json!([])
        );
    }
}
