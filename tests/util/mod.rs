//! Helpers shared by the system tests: the shipped configuration and scenarios.

use std::path::PathBuf;
use wl_model::VehicleModel;
use wl_params::MachineConfig;
use wl_sim::{Mode, Scenario, Stack, Timing, Trace};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `config/iha_machine.yaml`, loaded.
pub fn config() -> MachineConfig {
    MachineConfig::load(&root().join("config/iha_machine.yaml")).expect("shipped config loads")
}

/// A shipped scenario by name.
pub fn scenario(name: &str) -> Scenario {
    let path = root().join(format!("config/scenarios/{name}.yaml"));
    let text = std::fs::read_to_string(&path).expect("scenario readable");
    Scenario::parse(&text, &path.display().to_string()).expect("shipped scenario parses")
}

/// Runs `scn` with the shipped parameters, the given model, mode and step.
pub fn run(scn: &Scenario, model: VehicleModel, mode: Mode, step_s: f64) -> Trace {
    let mut c = config();
    c.plant.plant.model = model;
    c.plant.step_s = step_s;
    run_with(scn, &c, mode)
}

/// Runs `scn` with the parameters `c` (plant step and control period from it).
pub fn run_with(scn: &Scenario, c: &MachineConfig, mode: Mode) -> Trace {
    let step_s = c.plant.step_s;
    let stack = Stack {
        plant: &c.plant.plant,
        optimizer: &c.optimizer.params,
        cruise: &c.cruise.params,
        timing: Timing {
            step_s,
            control_period_s: c.cruise.period_s,
        },
    };
    wl_sim::simulate(scn, &stack, mode, &mut |_| {}).expect("mode fits the scenario")
}

/// Both vehicle models.
pub const MODELS: [VehicleModel; 2] = [VehicleModel::Simplified, VehicleModel::Elaborated];

/// Panics unless this process is in a network namespace that holds only
/// loopback (`wl_node::require_private_network`), so a DDS test run by hand
/// with plain `cargo test` fails at once instead of reaching the host's network.
pub fn require_private_network() {
    if let Err(e) = wl_node::require_private_network() {
        panic!("{e}");
    }
}

pub mod lockstep;
pub mod soak;
