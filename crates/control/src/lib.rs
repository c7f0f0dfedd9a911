//! Power management and cruise control of the wheel loader, as pure step
//! functions: the thesis's optimiser (lowest engine speed, largest capped
//! stroke, power check on the filtered pressure, Appendix C filters), its
//! gain-scheduled PID with bumpless transfer and anti-windup, and pitch
//! feed-forward (per-region constants or the steady-state model inverse).
//!
//! No DDS, clock, I/O or RNG: state in, state out, so the batch simulator
//! and the nodes compute the same commands.
//!
//! ```
//! use wl_control::filters::FirstOrderZ;
//! let g2 = FirstOrderZ { num: 0.2212, pole: 0.7788 };
//! assert!((g2.steady(1.0) - 1.0).abs() < 1e-12);
//! ```
#![deny(missing_docs)]

pub mod brake;
pub mod cruise;
pub mod filters;
pub mod guard;
pub mod inverse;
pub mod optimizer;
pub mod preview;
pub mod stability;

pub use brake::{BrakeParams, BrakeState};
pub use cruise::{
    AntiWindup, CruiseInput, CruiseOutput, CruiseParams, CruiseState, FeedForward, ParallelGains,
    PidForm, PidGains, Region, SpeedErrorUnit,
};
pub use guard::{CruiseGuard, Fault, Faults, GuardParams, SetpointGuard};
pub use inverse::SteadyInverse;
pub use optimizer::{MachineFacts, OptimizerOutput, OptimizerParams, OptimizerState, Strategy};
pub use preview::{ElevationProfile, LookAhead, PlanLimits, PreviewInput, PreviewParams};
