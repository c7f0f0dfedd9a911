//! ROS 2 parameter files and overrides → validated, typed parameters.
//!
//! A file is read in the rcl form (`<node pattern>: ros__parameters:`,
//! nested keys joined by `.`, `/**` for every node), flattened to the ROS 2
//! parameter model (scalars and 1-D arrays), and then read into the cores'
//! SI parameter types by [`Reader`], which checks type, finiteness and range
//! and remembers what it read, so a typo is an "unknown key" error. Every
//! error names the file, the line and the key:
//! `config/iha_machine.yaml:97: machine.circuit.relief_bar = -3: must be in (20, 700]`.
//!
//! ```
//! let text = "/**:\n  ros__parameters:\n    a_s: 0.5\n";
//! let f = wl_params::ParamFile::parse(text, "demo.yaml").unwrap();
//! let params = f.for_node("/any_node");
//! let r = wl_params::Reader::new(&params, "demo.yaml");
//! assert_eq!(r.f64("a_s", wl_params::Range::positive(1.0)).unwrap(), 0.5);
//! ```
#![deny(missing_docs)]

mod config;
mod control;
mod error;
mod file;
mod imu;
mod machine;
mod reader;
mod ros;
mod value;

pub use config::{Loaded, MachineConfig, NodeParams, NODE_NAMES};
pub use control::{
    ideal_top_speed_mps, read_cruise, read_optimizer, CruiseConfig, OptimizerConfig, REGION_NAMES,
    SAFE_STROKE_MAX_ABS,
};
pub use error::{ParamError, ParamErrorKind};
pub use file::{node_matches, parse_value, Entry, Origin, ParamFile, Section};
pub use imu::{read_terrain_pitch, TerrainPitchConfig};
pub use machine::{read_machine, read_plant, PlantConfig, StateLimits};
pub use reader::{Range, Reader, Spec};
pub use ros::{read_node_ros, ForeignPublishers, LockstepOperator, NodeRosConfig, ServiceMapping};
pub use value::ParamValue;
