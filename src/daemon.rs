//! `rovpilot run`: puts the daemon together in start-up order. Loads the
//! parameters, builds the vehicle, its parameter writer and the hub, opens the
//! `.tlog`, binds every endpoint, starts the built-in board when asked, then
//! runs the hub until the shutdown future completes and the hub has stopped
//! cleanly (see [`crate::hub`]).

use std::future::Future;
use std::path::PathBuf;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use tokio::sync::mpsc;

use crate::endpoint::{self, Endpoint};
use crate::hub::{Hub, HubConfig, SigningFiles};
use crate::link::Role;
use crate::link::{BOARD_QUEUE, HUB_QUEUE};
use crate::model::lti::PlantError;
use crate::params::file::{self as param_file, ParamFileError};
use crate::params::persist::{PersistError, Persister};
use crate::params::Param;
use crate::signing::keyfile::{self, KeyFileError};
use crate::signing::Signer;
use crate::sitl::board::{BoardConfig, SitlBoard};
use crate::tlog::{TlogError, TlogWriter};
use crate::vehicle::Vehicle;
use crate::web::{WebConfig, WebContext, WebError};

/// Why the daemon could not start.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    #[error(transparent)]
    Params(#[from] ParamFileError),
    #[error(transparent)]
    Tlog(#[from] TlogError),
    #[error(transparent)]
    Persist(#[from] PersistError),
    #[error("{dir}: {err}")]
    LogDir { dir: PathBuf, err: std::io::Error },
    #[error("endpoint {spec}: {err}")]
    Endpoint { spec: String, err: std::io::Error },
    // The source is printed after the context by `{:#}`.
    #[error("sitl")]
    Plant(#[from] PlantError),
    #[error("signing")]
    Signing(#[from] KeyFileError),
    #[error("the signing writer's thread could not start: {0}")]
    SigningThread(std::io::Error),
    #[error(transparent)]
    Web(#[from] WebError),
}

/// Where the vehicle's board is.
#[derive(Debug, Clone)]
pub enum BoardSpec {
    /// The built-in simulated board, in-process, at a pace.
    Sitl(Box<BoardConfig>, crate::sitl::Pace),
    /// A real (or separately simulated) board behind an endpoint.
    Endpoint(Endpoint),
    /// No board (a router only).
    None,
    /// A board this process drives itself (the scenario player): the daemon
    /// sends a sender into its hub here, and the owner brings its own links up.
    InProcess(mpsc::UnboundedSender<crate::link::HubTx>),
}

/// Everything `rovpilot run` needs.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Ground-station endpoints.
    pub gcs: Vec<Endpoint>,
    pub board: BoardSpec,
    /// The `.parm` file parameters live in.
    pub params_path: PathBuf,
    /// Folder for `.tlog` recordings.
    pub log_dir: Option<PathBuf>,
    /// JSON status file rewritten every second.
    pub status_path: Option<PathBuf>,
    /// How often link counters are logged.
    pub stats_interval: Duration,
    /// The MAVLink 2 signing key file; `None` is `signing.key` beside the
    /// parameter file, used if it exists (and written by SETUP_SIGNING).
    pub signing_key: Option<PathBuf>,
    /// The web page and mavlink2rest API (`--web`); `None` is off.
    pub web: Option<WebConfig>,
}

impl RunConfig {
    /// The signing key file and, beside it, the timestamp reservation.
    pub fn signing_files(&self) -> SigningFiles {
        let key = self.signing_key.clone().unwrap_or_else(|| {
            self.params_path
                .parent()
                .unwrap_or(std::path::Path::new("."))
                .join("signing.key")
        });
        SigningFiles {
            reservation: key.with_extension("timestamp"),
            key,
        }
    }
}

/// Endpoints used when no `--gcs` is given: QGroundControl's UDP port and a
/// local TCP server.
pub fn default_gcs() -> Vec<Endpoint> {
    ["udpout:127.0.0.1:14550", "tcpin:127.0.0.1:5760"]
        .iter()
        .filter_map(|s| s.parse().ok())
        .collect()
}

/// UTC `YYYYmmdd-HHMMSS` for file names.
pub fn utc_stamp(t: SystemTime) -> String {
    let [y, m, d, hh, mm, ss] = utc_civil(t);
    format!("{y:04}{m:02}{d:02}-{hh:02}{mm:02}{ss:02}")
}

/// UTC year, month, day, hour, minute and second of `t` (whole seconds;
/// the epoch for a time before it).
pub fn utc_civil(t: SystemTime) -> [i64; 6] {
    let secs = t
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    [y, m, d, rem / 3600, rem % 3600 / 60, rem % 60]
}

/// The error with the file's name instead of its whole path (STATUSTEXT has
/// 50 characters).
fn short_reason(msg: &str, path: &std::path::Path) -> String {
    match path.file_name().and_then(|n| n.to_str()) {
        Some(name) => msg.replace(&path.display().to_string(), name),
        None => msg.to_string(),
    }
}

/// Warns of ground-station endpoints reachable from other machines while
/// nothing is signed.
fn warn_if_open(gcs: &[Endpoint]) {
    use crate::endpoint::EndpointSpec as S;
    for ep in gcs {
        let addr = match &ep.spec {
            S::UdpIn { addr, .. } | S::TcpIn { addr } => addr.ip(),
            _ => continue,
        };
        if !addr.is_loopback() {
            tracing::warn!(
                "{ep} accepts commands from the network without signing; set a key (--signing-key or SETUP_SIGNING) and sign=required"
            );
        }
    }
}

/// Starts everything and runs until `shutdown` completes (a signal, in the
/// binary; whatever a test likes), then stops cleanly and returns.
pub async fn run(cfg: RunConfig, shutdown: impl Future<Output = ()>) -> Result<(), DaemonError> {
    // A broken parameter file does not stop the daemon: it runs on defaults,
    // refuses to arm and to change parameters, and leaves the file as it is.
    let (params, problem) = match param_file::load(&cfg.params_path) {
        Ok(p) => {
            tracing::info!("parameters from {}", cfg.params_path.display());
            (p, None)
        }
        Err(e) => {
            tracing::error!("{e}; running on defaults, arming refused, the file is kept as it is");
            (
                crate::params::ParamStore::default(),
                Some(short_reason(&e.to_string(), &cfg.params_path)),
            )
        }
    };
    let sys_id = params.value(Param::SYSID_THISMAV) as u8;
    let mut vehicle = Vehicle::new(params);
    if let Some(p) = problem {
        vehicle.set_params_problem(p);
    }
    let tlog = match &cfg.log_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| DaemonError::LogDir {
                dir: dir.clone(),
                err: e,
            })?;
            let path = dir.join(format!("rovpilot-{}.tlog", utc_stamp(SystemTime::now())));
            tracing::info!("recording to {}", path.display());
            Some(TlogWriter::create(&path)?)
        }
        None => None,
    };
    let files = cfg.signing_files();
    let key = keyfile::load_key(&files.key)?;
    if key.is_none() && cfg.signing_key.is_some() {
        return Err(KeyFileError::Io {
            path: files.key.clone(),
            err: std::io::ErrorKind::NotFound.into(),
        }
        .into());
    }
    let signer = Signer::new(key, keyfile::load_reservation(&files.reservation)?);
    match key {
        Some(_) => tracing::info!("MAVLink 2 signing key from {}", files.key.display()),
        None => warn_if_open(&cfg.gcs),
    }
    let persister = Persister::start(cfg.params_path.clone())?;
    let (tx, rx) = mpsc::channel(HUB_QUEUE);
    // The board's links have a queue of their own, which the hub reads
    // first: control is never queued behind ground-station traffic.
    let (board_tx, board_rx) = mpsc::channel(BOARD_QUEUE);
    let hub = Hub::new(
        vehicle,
        HubConfig {
            tlog,
            log_dir: cfg.log_dir.clone(),
            status_path: cfg.status_path.clone(),
            stats_interval: cfg.stats_interval,
            signer,
            signing_files: files,
        },
        persister,
    )
    .map_err(DaemonError::SigningThread)?
    .with_board_queue(board_rx);
    // Ground stations' UDP endpoints are read by the hub itself; the other
    // transports run as tasks that queue to it.
    let mut udp = Vec::new();
    for spec in &cfg.gcs {
        let bad = |e| DaemonError::Endpoint {
            spec: spec.to_string(),
            err: e,
        };
        match endpoint::bind_udp(spec, Role::Gcs).map_err(bad)? {
            Some(u) => udp.push(u),
            None => endpoint::spawn(spec.clone(), Role::Gcs, tx.clone())
                .await
                .map_err(bad)?,
        }
        tracing::info!("ground stations on {spec}");
    }
    let hub = hub.with_udp(udp);
    let hub = match &cfg.web {
        Some(web) => {
            web.check(key.is_some())?;
            let (status_tx, status_rx) = tokio::sync::watch::channel(std::sync::Arc::from("{}"));
            let plant = match &cfg.board {
                BoardSpec::Sitl(bc, _) => Some(bc.plant.clone()),
                _ => None,
            };
            let ctx = WebContext {
                log_dir: cfg.log_dir.clone(),
                plant,
                status: Some(status_rx),
            };
            crate::web::start(web.clone(), tx.clone(), ctx).await?;
            hub.with_status_watch(status_tx)
        }
        None => hub,
    };
    match &cfg.board {
        BoardSpec::Sitl(bc, pace) => {
            // The built-in board belongs to this vehicle's system.
            let board = SitlBoard::new(BoardConfig {
                sys_id,
                ..(**bc).clone()
            })?;
            tokio::spawn(crate::sitl::run_in_process(board, board_tx.clone(), *pace));
            tracing::info!("built-in SITL board running");
        }
        BoardSpec::Endpoint(spec) => {
            endpoint::spawn(spec.clone(), Role::Board, board_tx.clone())
                .await
                .map_err(|e| DaemonError::Endpoint {
                    spec: spec.to_string(),
                    err: e,
                })?;
            tracing::info!("board on {spec}");
        }
        BoardSpec::None => tracing::warn!("no board: routing only, no attitude"),
        BoardSpec::InProcess(to) => {
            let _ = to.send(board_tx.clone());
        }
    }
    drop(tx);
    drop(board_tx);
    // The hub runs in this future, which the binary's current-thread
    // runtime polls ahead of the endpoint tasks whenever it is woken. As a
    // task of its own it saves a turn of the event loop per wake-up (an
    // `epoll_wait` that returns at once), but the flood bench's p99 under
    // load was then 1.40-2.00x idle against 1.03-1.49x: priority wins.
    hub.run(rx, shutdown).await;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_stamp_known_dates() {
        let t = UNIX_EPOCH + Duration::from_secs(1_700_000_000);
        assert_eq!(utc_stamp(t), "20231114-221320");
        assert_eq!(utc_stamp(UNIX_EPOCH), "19700101-000000");
    }
}
