fn main() -> std::process::ExitCode {
    wl_node::main("node_container", wl_node_container::run)
}
