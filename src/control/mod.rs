//! Heading and depth control, pure maths. Depth: ArduSub's vertical
//! position-velocity-acceleration cascade ([`depth`]), flown offline on the
//! heave model as the depth benchmark ([`depth_sim`]). Heading: the paper's PI controller on yaw
//! ([`pi`]), ArduSub's heading hold (angle P into a rate PID, with its
//! input shaping and release rule: [`ardusub_yaw`]), the PI's reference
//! shaping of a commanded heading ([`shaping`]), the offline closed-loop simulation of a step through a plant
//! model ([`sim`]), and step-response metrics ([`metrics`]).
//!
//! In: heading errors and sample times (controller), a plant model and gains
//! (simulation). Out: differential thruster PWM, simulated responses and their
//! figures. The daemon's heading-hold modes and the offline tools use the same
//! controller code, so what is simulated is what flies.

pub mod ardusub_yaw;
pub mod depth;
pub mod depth_sim;
pub mod metrics;
pub mod pi;
pub mod shaping;
pub mod sim;

pub use metrics::StepMetrics;
pub use pi::{Pi, PiConfig, PiTerms};
pub use shaping::TargetShaper;
