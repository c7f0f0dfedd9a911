//! Physics of the wheel loader's hydrostatic drive: a diesel engine with its
//! governor, a variable-displacement pump, a closed two-line circuit with
//! charge, flushing and relief valves, four parallel fixed-displacement wheel
//! motors, and the vehicle (simplified one-wheel or elaborated four-wheel);
//! and the error model of the pitch sensor ([`sensor`]).
//!
//! The crate is pure: it reads no clock, does no I/O, holds no RNG and
//! depends on nothing but `std` and `serde`. The caller owns the state and
//! steps it with a fixed `dt`, so a batch run, a lockstep run over DDS and a
//! test all compute bit-identical traces. Everything is SI; [`units`]
//! converts at the edges.
//!
//! ```
//! # fn demo(params: &wl_model::PlantParams) {
//! use wl_model::{step, PlantInput, PlantState, units::rpm_to_rad_s};
//! let mut x = PlantState::at_rest(params);
//! let u = PlantInput::new(rpm_to_rad_s(1200.0), 0.5);
//! for _ in 0..1000 {
//!     x = step(params, &x, &u, 1e-3).0;
//! }
//! assert!(x.speed_mps > 0.0);
//! # }
//! ```
#![deny(missing_docs)]

pub mod map;
pub mod params;
pub mod plant;
pub mod sensor;
pub mod units;

pub use params::{
    CircuitParams, EngineParams, Inconsistent, MapSource, MotorParams, PlantParams, PumpParams,
    ServiceBrakeParams, TireParams, VehicleModel, VehicleParams, VolumetricLoss,
};
pub use plant::{
    step, wheel_speed_ratios, MotorSetting, PlantInput, PlantOutput, PlantState, WHEEL_NAMES,
};
