//! A node's parameters at run time, served as `ros2 param` expects (the
//! six `rcl_interfaces` services and `/parameter_events`), and their client.
//!
//! ros2-client serves parameter services only with the Enhanced service
//! mapping and without descriptors or whole-set validation (docs/dev/ros2-client-notes.md, "Parameters"), so
//! the nodes turn its services off and serve the six `rcl_interfaces`
//! services here, by default with the mapping rmw_cyclonedds_cpp uses
//! (`parameter_service_mapping`).
//!
//! - Every key the node reads from its parameter file(s) is declared, with
//!   the type and range the loader checks ([`wl_params::Spec`]) and the
//!   comment that documents it in the file as description.
//! - A set is validated exactly as at start-up (type, range, rules across
//!   keys such as contiguous gain bands: [`wl_params::MachineConfig::with_node`]).
//!   `set_parameters_atomically` applies all or none; `set_parameters`
//!   follows rclcpp, one result per parameter, each applied on top of the
//!   ones before it only if the whole configuration stays valid. A refused
//!   set keeps the old values and says why.
//! - Keys the node cannot change while running are read-only: the machine
//!   (`machine.*`), timing (`period_s`, `step_s`, `model`), the
//!   reference shaper the optimiser and the controller share, and the
//!   ROS-level keys (`use_sim_time`, `lockstep`, the mapping).
//! - Each change is published on `/parameter_events`.
//!
//! [`ParamStore`] is the logic (no DDS, unit-tested); [`ParamServer`] puts
//! it on DDS.
//!
//! The parts: `value` (ROS parameter values ↔ ours), `store` (the
//! declared parameters and their sets), `gate` (the bound on requests),
//! `server` (the services on DDS, on a thread of their own), `follower`
//! (the optimiser following the controller's guard), `client` (what
//! `ros2 param` does) and `table` (docs/reference/parameters.md).

mod client;
mod follower;
mod gate;
mod server;
mod store;
mod table;
mod value;

pub use client::ParamClient;
pub use follower::GuardFollower;
pub use gate::{
    Gated, RequestGate, MAX_NAMES_PER_REQUEST, MAX_REQUEST_BYTES, REQUESTS_PER_S, REQUEST_BURST,
};
pub use server::{ParamHandle, ParamServer, Request};
pub use store::{ParamStore, SetOutcome};
pub use table::markdown_table;
pub use value::{from_msg, to_msg};

/// Request/reply QoS of the services (rclcpp's services default: reliable,
/// volatile, keep-last 10).
pub(crate) fn service_qos() -> ros2_client::QosProfile {
    wl_msgs::topics::Qos::state(10).writer_profile()
}

#[cfg(test)]
mod tests;
