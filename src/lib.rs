//! rovpilot: a topside MAVLink autopilot for small tethered underwater vehicles.
//!
//! # Layout
//!
//! Pure, synchronous code (no I/O; tested and benchmarked without sockets):
//! - [`mav`]: MAVLink frames as wire bytes: the splitter that finds them in a
//!   stream, target lookup for routing, the encoder for our own messages,
//!   MAVLink 2 signatures.
//! - [`router`]: MAVLink's routing rules: which links a frame goes to.
//! - [`params`]: the typed parameter table, the live store and its `.parm` file.
//! - [`estimator`]: attitude from the board's IMU (the paper's complementary filter).
//! - [`mixer`]: surge/yaw/heave demands to thruster pulses.
//! - [`control`]: the paper's PI yaw controller, offline closed-loop step
//!   simulation, step-response metrics.
//! - [`vehicle`]: the ArduSub-compatible autopilot component: modes, arming,
//!   commands, parameters, telemetry, as a state machine fed frames and time.
//! - [`sitl::plant`], [`sitl::board`]: the paper's yaw model, discretised
//!   exactly, inside a simulated board with an MPU-9250 model.
//! - [`tlog`]: `.tlog` recording and reading.
//! - [`tune`]: closed-loop transfer functions, poles, stability margins, and
//!   the tuners behind one `Tuner` trait (root locus, GA, MPA, LQR with its
//!   own Riccati solver) over one cost (ITAE, ISE, IAE, penalties);
//!   robustness studies.
//! - [`ident`]: system identification: excitation signals, input/output from
//!   `.tlog`s and CSVs, ARX, ARMAX and continuous transfer-function fits,
//!   their conversion to continuous time, fit and residual tests.
//! - [`signing`]: MAVLink 2 signing policy: verdicts on incoming frames,
//!   replay windows, timestamps that only grow, key and reservation files.
//! - [`fuzzing`]: the fuzz targets' bodies, with the property each checks.
//!
//! Files out:
//! - [`plot`]: the paper's figures (steps, Bode, GA gains, root-locus
//!   contour, inertia sweep) as SVG or PNG.
//!
//! Asynchronous I/O (tokio):
//! - [`link`]: the messages between endpoints and the hub, and link counters.
//! - [`endpoint`]: serial, UDP, TCP and Unix-socket transports from URLs; reconnection.
//! - [`hub`]: the task every frame passes through: signing gate, record,
//!   route, vehicle.
//! - [`sitl`]: runs a simulated board in-process, on a pseudo-terminal or
//!   behind any endpoint, at N times real time or in lock-step.
//! - [`daemon`]: `rovpilot run`, everything started in order.
//! - [`gcs_client`]: a small blocking ground-station client for the tools
//!   (`tune --apply`).
//! - [`scenario`]: scenario files (parsed purely), played in lock-step
//!   through the whole daemon, reported as text, JSON, CSV and JUnit.

pub mod control;
pub mod daemon;
pub mod endpoint;
pub mod estimator;
pub mod fuzzing;
pub mod gcs_client;
pub mod hub;
pub mod ident;
pub mod link;
pub mod mav;
pub mod mixer;
pub mod model;
pub mod params;
pub mod plot;
pub mod router;
pub mod scenario;
pub mod signing;
pub mod sitl;
pub mod tlog;
pub mod tune;
pub mod vehicle;
