//! System tests: one binary (as ripgrep does), a module per area.
//! `scenario_*`: the model held to the thesis's facts; `cli_*`: the command;
//! `nodes_*`: the ROS 2 node set over DDS; `world_*`: the world it steps.

mod analysis;
mod cli;
mod conventions;
mod nodes;
mod params;
mod safety;
mod scenario_control;
mod scenario_facts;
mod scenario_predictive;
mod util;
mod world;
