//! System tests: one binary (as ripgrep does), a module per area.
//! `scenario_*`: the model held to the thesis's facts; `cli_*`: the command;
//! `world_*`: the world the nodes step; `safety_*`: the guards in the batch
//! simulator. Deterministic: nothing here opens DDS or reads the wall clock
//! for a verdict. The node set over DDS is the `dds` target (tests/dds.rs);
//! the node cores on virtual time are crates/nodes/core/tests. `docs_*`: the
//! documentation against the code.

mod analysis;
mod batch;
mod cli;
mod docs;
mod params;
mod safety;
mod scenario_braking;
mod scenario_control;
mod scenario_cycle;
mod scenario_facts;
mod scenario_pid_forms;
mod scenario_predictive;
mod scenario_reverse;
// Shared with the `dds` target; each uses a part.
#[allow(dead_code)]
mod util;
mod world;
