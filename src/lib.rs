//! rovpilot: a topside MAVLink autopilot for small tethered underwater vehicles.
//!
//! # Layout
//!
//! In layers, bottom up: a module uses only modules of its own layer or
//! below (`tests/architecture.rs` checks it for the maths, the workflow, the
//! wire and the vehicle, which also reads no clock of its own).
//!
//! Maths (pure, synchronous; tested and benchmarked without sockets):
//! - [`model`]: the vehicle's models: yaw (transfer functions and state
//!   space with exact discretisation, the paper's plant specs), heave and
//!   surge, the thruster, polynomials, angle wrap.
//! - [`control`]: the one PI controller (the paper's heading loop, ACRO's
//!   rate loop), ArduSub's depth cascade (ALT_HOLD's), ArduSub's heading
//!   hold as a pure controller (YAW_CTRL 1),
//!   the PI's shaping of a commanded heading (YAW_INPUT_TC), offline
//!   closed-loop step simulation, step-response metrics.
//! - [`sensors`]: the sensor room: attitude from the board's IMU (the
//!   paper's complementary filter, the gyro's bias learnt while running),
//!   the compass correction, the field check, the sphere, ellipsoid and
//!   circle fits the calibrations use, and depth from the pressure sensor.
//! - [`mixer`]: surge/yaw/heave demands to thruster pulses.
//! - [`tune`]: closed-loop transfer functions, poles, stability margins, and
//!   the tuners (root locus, GA, MPA, LQR) behind one interface, the search
//!   loop they share and their registry by name; each method's design of
//!   the depth loop beside it (`tune::depth`: ALT_HOLD's law, its poles and
//!   margins linearised, its figures flown on the depth benchmark).
//!
//! MAVLink on the wire, and the files (synchronous; file I/O only):
//! - [`mav`]: frames as wire bytes: the splitter that finds them in a
//!   stream, target lookup for routing, the encoder for our own messages,
//!   MAVLink 2 signatures.
//! - [`router`]: MAVLink's routing rules: which links a frame goes to.
//! - [`params`]: the typed parameter table and its handles, the live store,
//!   the `.parm` file and the durable writer that persists it.
//! - [`tlog`]: `.tlog` recording and reading.
//! - [`recorder`]: the daemon's recording policy: a `.tlog` per start and
//!   per arming, the log folder kept within a size cap and an age.
//! - [`logs`]: log download over MAVLink (ArduPilot's LOG_* protocol)
//!   from the `--log` folder: listings, paced LOG_DATA, erase.
//! - [`signing`]: MAVLink 2 signing policy (verdicts, replay windows,
//!   timestamps that only grow) and its key and reservation files.
//!
//! The engineering workflow (synchronous; reads logs, writes figures):
//! - [`ident`]: system identification: excitation signals, input/output from
//!   `.tlog`s and CSVs, ARX, ARMAX and continuous transfer-function fits,
//!   their conversion to continuous time, fit and residual tests.
//! - [`plot`]: the paper's figures (steps, Bode, GA gains, root-locus
//!   contour, inertia sweep) as SVG or PNG.
//! - [`workflow`]: `experiment`, `identify`, `autotune` and `analyze
//!   compare` as functions of plain settings returning structured results
//!   (the binary only prints them); experiment and autotune drive a running
//!   daemon through [`gcs_client`], so this one sits with the tools on top.
//!
//! The vehicle (a pure state machine fed frames and time):
//! - [`vehicle`]: the ArduSub-compatible autopilot component: flight modes
//!   as units with one registry, arming, commands, the parameter protocol,
//!   telemetry, failsafes.
//!
//! The daemon (asynchronous I/O, tokio):
//! - [`link`]: the messages between endpoints and the hub, link counters,
//!   and the UDP socket layer both use (batched I/O, packing).
//! - [`endpoint`]: endpoint URLs (parsed purely) and the table of the
//!   transports they name (serial, UDP, TCP, Unix socket), each its own file;
//!   reconnection; unreachable peers.
//! - [`sitl`]: the simulated board (pure: sensor models around a plant from
//!   [`model`], the water it moves in) and its runners: in-process, on a pseudo-terminal, or behind
//!   any endpoint, at N times real time or in lock-step; and the board's
//!   real firmware in an emulated ATmega2560 (simavr) with an MPU-9250
//!   register model and an MS5837 depth sensor on its I2C bus, its pins read as its motor drivers or ESCs read them
//!   driving the same plant (the emulator only with
//!   the `emulator` feature: it builds C against libelf and libclang).
//! - [`hub`]: the task every frame passes through: signing gate, record,
//!   route, vehicle; it reads ground stations' UDP sockets itself, polls
//!   only the sources that woke it, and keeps its own timer (a timerfd).
//! - [`web`]: the browser end: an HTTP server (axum) with mavlink2rest's
//!   WebSocket and REST API in the legacy JSON schema Cockpit parses (each
//!   WebSocket client a ground-station link of the hub), the BlueOS
//!   services Cockpit asks (its settings store among them), rovpilot's own
//!   page, and the guard that lets only the pilot's pages command.
//! - [`daemon`]: `rovpilot run`, everything started in order and stopped
//!   cleanly.
//! - [`realtime`]: the control loop's thread at a real-time priority (or a
//!   lower nice value) where the system allows.
//!
//! Tools on top (clients of a running daemon):
//! - [`gcs_client`]: a small blocking ground-station client (`tune --apply`,
//!   `experiment`, `autotune`).
//! - [`scenario`]: scenario files (parsed purely), played in lock-step
//!   through the whole daemon, reported as text, JSON, CSV and JUnit.
//! - [`benchmark`]: `analyze benchmark`: every heading controller (the
//!   paper's PI, its robust and searched gains, ArduSub's cascade with Sub
//!   defaults and searched) flown through the daemon by the scenario
//!   runner on each plant case, measured by the scenario criteria; and
//!   `analyze depth --daemon`: the depth benchmark flown the same way.
//! - [`fuzzing`]: the fuzz targets' bodies, with the property each checks.

pub mod benchmark;
pub mod control;
pub mod daemon;
pub mod endpoint;
pub mod fuzzing;
pub mod gcs_client;
pub mod hub;
pub mod ident;
pub mod link;
pub mod logs;
pub mod mav;
pub mod mixer;
pub mod model;
pub mod params;
pub mod plot;
pub mod realtime;
pub mod recorder;
pub mod router;
pub mod scenario;
pub mod sensors;
pub mod signing;
pub mod sitl;
pub mod tlog;
pub mod tune;
pub mod vehicle;
pub mod web;
pub mod workflow;
