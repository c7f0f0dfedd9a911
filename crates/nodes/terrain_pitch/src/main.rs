//! The `terrain_pitch` node: see the `wl_terrain_pitch` library.
fn main() -> std::process::ExitCode {
    wl_node::main("terrain_pitch", wl_terrain_pitch::run)
}
