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

/// `config/iha_machine.yaml` with the retuned gains of
/// `config/tuned/gains.yaml`: for the plant and beyond-the-thesis facts
/// that need a controller with margin on this plant (the thesis's gains, the
/// default, limit-cycle on the simplified model's 10° ramp; docs/control.md).
pub fn tuned() -> MachineConfig {
    MachineConfig::load_with(
        &root().join("config/iha_machine.yaml"),
        &[root().join("config/tuned/gains.yaml")],
    )
    .expect("shipped tuned overlay loads")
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

/// A ROS_DOMAIN_ID (1..=232) that no other test process in this network
/// namespace holds while this one lives, so DDS tests can run side by side.
///
/// nextest runs each test in a process of its own, so a counter always
/// starts at 0 and a process id spreads only by chance: last time two
/// lockstep runs drew one domain, paired each other's messages and hung.
/// An id is claimed by listening on TCP port 27400 + id on loopback (DDS
/// here is UDP only): exclusive within the namespace, which is exactly
/// where domains could collide, and released by the kernel when the
/// process ends, however it ends. Refuses to run outside a private network
/// namespace.
pub fn fresh_domain() -> u16 {
    use std::sync::Mutex;
    require_private_network();
    static HELD: Mutex<Vec<std::net::TcpListener>> = Mutex::new(Vec::new());
    const COUNT: u16 = 232;
    // Start where the process id points, so claims rarely contend.
    let start = (std::process::id() % u32::from(COUNT)) as u16;
    for i in 0..COUNT {
        let domain = 1 + (start + i) % COUNT;
        if let Ok(claim) = std::net::TcpListener::bind(("127.0.0.1", 27_400 + domain)) {
            HELD.lock().unwrap_or_else(|e| e.into_inner()).push(claim);
            return domain;
        }
    }
    panic!("all {COUNT} test domains are held by other test processes");
}

pub mod lockstep;
pub mod soak;
