//! The `cruise_controller` node: see the `wl_cruise_controller` library.
fn main() -> std::process::ExitCode {
    wl_node::main("cruise_controller", wl_cruise_controller::run)
}
