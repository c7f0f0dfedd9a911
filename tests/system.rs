//! System tests: one binary (as ripgrep does), a module per area.
//! `scenario_*`: the model held to the thesis's facts; `cli_*`: the command.

mod analysis;
mod cli;
mod params;
mod scenario_control;
mod scenario_facts;
mod util;
