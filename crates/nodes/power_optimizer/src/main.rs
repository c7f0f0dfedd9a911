//! The `power_optimizer` node: see the `wl_power_optimizer` library.
fn main() -> std::process::ExitCode {
    wl_node::main("power_optimizer", wl_power_optimizer::run)
}
