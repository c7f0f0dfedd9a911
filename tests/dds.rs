//! The node set over DDS: processes, the wall clock, `launch`, the ROS 2
//! conventions (parameter services, remapping, `/rosout`), and lockstep
//! through four processes. Load sensitive, so not part of plain `cargo
//! test` (`test = false` in Cargo.toml): `scripts/test.sh` runs this target
//! on its own, inside a private network namespace, with nextest's bounded
//! retries (`cargo nextest run --test dds --retries 2`) and prints the
//! flaky count. Run by hand: `scripts/in-netns cargo nextest run --test dds`
//! (or `cargo test --test dds`). The behaviour these tests see is tested
//! deterministically on the cores (crates/nodes/core/tests/virtual_time.rs).

mod conventions;
mod first_run;
mod fleet;
mod hosts;
mod nodes;
mod security;
mod soak_nodes;
// Shared with the `system` target; each uses a part.
#[allow(dead_code)]
mod util;
