//! `wheel-loader`: the one command of the project. Subcommands only wire the
//! crates together; exit code 2 means an error (bad file, bad key, I/O).

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod analyze;
mod args;
mod bag;
mod bag_plot;
mod bridge;
mod compare;
mod inverse_fit;
mod launch;
mod plant_fit;
mod plots;
mod record;
mod replay;
mod security;
mod simulate;
mod soak;
mod sweep;
mod tap;
mod thesis_table;

/// Simulation and cruise control of a hydrostatic wheel-loader drive.
#[derive(Parser)]
#[command(name = "wheel-loader", version, about)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scenario in the batch simulator (no DDS) and write trace, summary and plots.
    Simulate(simulate::Args),
    /// Linearise the drive per gain region: margins, closed-loop poles and step metrics beside the thesis's.
    Analyze(analyze::Args),
    /// docs/control.md's thesis-vs-project table from the figures of scripts/figures.sh.
    ThesisTable(thesis_table::Args),
    /// Fit the motor and pump displacements and the line volume jointly to the thesis's facts (docs/model.md's table).
    PlantFit(plant_fit::Args),
    /// Fit the optimiser's assumed efficiencies to the thesis's open-loop ramp times and level-ground error (docs/control.md's table).
    InverseFit(inverse_fit::Args),
    /// Run one scenario in several modes; one table (markdown, JSON) and overlaid plots.
    Compare(compare::Args),
    /// Start the four ROS 2 nodes (plant_sim, terrain_pitch, power_optimizer, cruise_controller) over DDS; with a scenario, drive and record it.
    Launch(launch::Args),
    /// Record the node set's topics to a rosbag2 bag (MCAP storage), like `ros2 bag record`, without a ROS install.
    Record(record::Args),
    /// Serve every topic of the graph to Foxglove or Lichtblick (Foxglove WebSocket protocol, as foxglove_bridge).
    Bridge(bridge::Args),
    /// Draw simulate's plots from a rosbag2 bag of the node set (MCAP or sqlite3 storage).
    BagPlot(bag_plot::Args),
    /// Write the soak's seeded random scenario (setpoints, terrain, fault windows) for simulate or launch --lockstep.
    SoakScenario(soak::Args),
    /// DDS Security keystores as SROS2 makes them (create-keystore, create-enclave, create-permission), without a ROS install.
    Security(security::Args),
    /// Many batch runs over a grid or random sample of parameters and scenario fields, on every core; one summary row per run (CSV, Arrow IPC) and plots; `--shard K/N` and `sweep merge`.
    Sweep(sweep::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Simulate(a) => simulate::run(&a),
        Cmd::Analyze(a) => analyze::run(&a),
        Cmd::Compare(a) => compare::run(&a),
        Cmd::ThesisTable(a) => thesis_table::run(&a),
        Cmd::PlantFit(a) => plant_fit::run(&a),
        Cmd::InverseFit(a) => inverse_fit::run(&a),
        Cmd::Launch(a) => launch::run(&a),
        Cmd::Record(a) => record::run(&a),
        Cmd::Bridge(a) => bridge::run(&a),
        Cmd::BagPlot(a) => bag_plot::run(&a),
        Cmd::SoakScenario(a) => soak::run(&a),
        Cmd::Sweep(a) => sweep::run(&a),
        Cmd::Security(a) => security::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
