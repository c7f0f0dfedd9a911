//! The `plant_sim` node: see the `wl_plant_sim` library.
fn main() -> std::process::ExitCode {
    wl_node::main("plant_sim", wl_plant_sim::run)
}
