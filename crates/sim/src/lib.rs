//! The deterministic batch simulator: scenarios (terrain, setpoints, fixed
//! commands), the fixed-step runner that steps the pure plant and samples a
//! driver at its control period, the CSV trace and the run summary.
//!
//! No DDS, no clock, no file system: the CLI reads files and writes outputs;
//! the node set runs the same cores with the same steps, so its traces can
//! be compared with these.
//!
//! ```
//! let text = "name: demo\nduration_s: 1\ncommands:\n  engine_rpm: [{t_s: 0, value: 1200}]\n  stroke_percent: [{t_s: 0, value: 50}]\n";
//! let scn = wl_sim::Scenario::parse(text, "demo.yaml").unwrap();
//! assert_eq!(scn.mode, wl_sim::Mode::Fixed);
//! ```
#![deny(missing_docs)]

pub mod faults;
pub mod imu;
pub mod injector;
pub mod metrics;
pub mod rng;
pub mod runner;
pub mod sample_codec;
pub mod scenario;
pub mod signals;
pub mod soak;
pub mod split;
pub mod stack;
pub mod terrain;
pub mod trace;
pub mod world;

pub use faults::{FaultKind, FaultWindow, Injected};
pub use injector::FaultInjector;
pub use metrics::{summarize, Summary, SummaryBuilder};
pub use runner::{run, run_into, Driver, FixedDriver, RunInfo, SampleSink, Timing, Trace};
pub use scenario::{Mode, Profile, Scenario, ScenarioError};
pub use signals::{
    Command, ControlTerms, GuardedSetpoint, Observation, OfferedSetpoint, PlantReading, Reading,
    Sample, StackInput,
};
pub use split::{CruiseHalf, OptimizerHalf};
pub use stack::{guarded_input, simulate, simulate_into, ControlStack, Stack};
pub use terrain::Terrain;
pub use world::World;
