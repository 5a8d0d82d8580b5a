//! The pure models: everything about the yaw axis that is maths and nothing
//! else, shared by the simulated board, the controller's offline simulation,
//! the tuners, identification and the plots.
//!
//! - [`lti`]: transfer functions, state space in controllable canonical form,
//!   exact zero-order-hold discretisation.
//! - [`plants`]: the paper's plant models (first principles, equation 18,
//!   the ARMAX of equation 20) with their common effects, from specs and files.
//! - [`poly`]: polynomial arithmetic, evaluation and roots.
//! - [`angle`]: the one angle wrap.
//!
//! In: physical parameters, coefficients, model files' text. Out: discrete
//! plants to step, transfer functions, roots. Nothing here imports the daemon,
//! tokio or any I/O.

pub mod angle;
pub mod lti;
pub mod plants;
pub mod poly;

pub use angle::wrap_pi;
