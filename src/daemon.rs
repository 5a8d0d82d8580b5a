//! `rovpilot run`: puts the daemon together in start-up order. Loads the
//! parameters, builds the vehicle, its parameter writer and the hub, opens the
//! `.tlog`, binds every endpoint, starts the built-in board when asked, then
//! runs the hub until the shutdown future completes and the hub has stopped
//! cleanly (see [`crate::hub`]).

use std::future::Future;
use std::path::PathBuf;
use std::time::{Duration, SystemTime};

use tokio::sync::mpsc;

use crate::endpoint::{self, Endpoint};
use crate::hub::{Hub, HubConfig, SigningFiles};
use crate::link::Role;
use crate::link::{BOARD_QUEUE, HUB_QUEUE};
use crate::model::lti::PlantError;
use crate::params::file::{self as param_file, ParamFileError};
use crate::params::persist::{PersistError, Persister};
use crate::params::Param;
use crate::recorder::{self, LogPolicy, Recorder};
use crate::signing::keyfile::{self, KeyFileError};
use crate::signing::Signer;
use crate::sitl::board::{BoardConfig, SitlBoard};
use crate::tlog::TlogError;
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
    /// Folder for `.tlog` recordings; `None`: nothing is recorded.
    pub log_dir: Option<PathBuf>,
    /// What that folder may hold (the oldest logs deleted first).
    pub log_policy: LogPolicy,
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

/// Says where the parameters come from: the file, or defaults until the
/// first PARAM_SET creates it (its folder made now, so that write finds it).
fn announce_params(path: &std::path::Path) {
    if path.exists() {
        tracing::info!("parameters from {}", path.display());
        return;
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Err(e) = std::fs::create_dir_all(dir) {
            tracing::warn!(
                "{}: {e}; parameter changes will not be saved",
                dir.display()
            );
        }
    }
    tracing::info!(
        "no parameter file yet at {}: defaults, created on the first PARAM_SET",
        path.display()
    );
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
            announce_params(&cfg.params_path);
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
    let recorder = match &cfg.log_dir {
        Some(dir) => {
            let r = Recorder::start(dir, cfg.log_policy, SystemTime::now())?;
            tracing::info!(
                "recording to {} (a new file per arming; the folder kept within {})",
                r.path().display(),
                recorder::describe(cfg.log_policy)
            );
            Some(r)
        }
        None => {
            tracing::info!("not recording (log off)");
            None
        }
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
            recorder,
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
                bag_file: Some(
                    cfg.params_path
                        .parent()
                        .unwrap_or(std::path::Path::new("."))
                        .join("bag.json"),
                ),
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
