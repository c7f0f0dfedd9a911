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
/// loopback (`scripts/in-netns`, which `scripts/test.sh` uses), so that a
/// test which opens DDS participants can never put traffic on the host's
/// network, even when someone runs it by hand with plain `cargo test`.
/// `/proc/net/dev` lists the interfaces of the caller's own namespace.
pub fn require_private_network() {
    let dev = std::fs::read_to_string("/proc/net/dev").unwrap_or_default();
    let others: Vec<&str> = dev
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(str::trim)
        .filter(|n| *n != "lo")
        .collect();
    assert!(
        others.is_empty(),
        "this test opens DDS participants and must run inside a private network \
         namespace: scripts/in-netns cargo test … (scripts/test.sh does); interfaces here: {others:?}"
    );
}
