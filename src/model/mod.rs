//! The pure models: everything about the vehicle's motion that is maths and
//! nothing else, shared by the simulated board, the controller's offline
//! simulation, the tuners, identification and the plots.
//!
//! - [`lti`]: transfer functions, state space in controllable canonical form,
//!   exact zero-order-hold discretisation.
//! - [`plants`]: the paper's plant models (first principles, equation 18,
//!   the ARMAX of equation 20) with their common effects, from specs and files.
//! - [`thruster`]: one thruster: the paper's gain and lag, the ESC's dead zone.
//! - [`heave`]: vertical motion: buoyancy, drag, the surface and the bottom.
//! - [`surge`]: forward motion under the two rear thrusters yaw shares.
//! - [`poly`]: polynomial arithmetic, evaluation and roots.
//! - [`angle`]: the one angle wrap.
//!
//! In: physical parameters, coefficients, model files' text. Out: discrete
//! plants to step, transfer functions, roots. Nothing here imports the daemon,
//! tokio or any I/O.

pub mod angle;
pub mod heave;
pub mod lti;
pub mod plants;
pub mod poly;
pub mod surge;
pub mod thruster;

pub use angle::wrap_pi;
