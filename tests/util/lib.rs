//! Helpers shared by the system tests (paths, the default configuration).

use std::path::PathBuf;

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `config/iha_machine.yaml`.
pub fn machine_yaml() -> PathBuf {
    root().join("config/iha_machine.yaml")
}
