//! `--isolated`: the launch re-run inside a private network namespace.

use super::supervise::describe;
use anyhow::{bail, Context as _, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Set in the environment of a launch re-run inside the namespace.
pub(super) const INSIDE_ENV: &str = "WL_LAUNCH_ISOLATED";

/// The script that makes the namespace: beside the working directory's
/// checkout, else the one this binary was built from.
fn in_netns() -> Result<PathBuf> {
    let here = PathBuf::from("scripts/in-netns");
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/in-netns");
    [here, built]
        .into_iter()
        .find(|p| p.is_file())
        .context("scripts/in-netns not found (run from the repository, or without --isolated inside your own namespace)")
}

pub(super) fn run_isolated(foxglove: Option<std::net::SocketAddr>) -> Result<()> {
    let exe = std::env::current_exe().context("cannot find the wheel-loader executable")?;
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--isolated")
        .collect();
    let script = in_netns()?;
    eprintln!(
        "launch: inside a private network namespace ({})",
        script.display()
    );
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    let mut cmd = Command::new(&script);
    cmd.arg(&exe).args(&args).env(INSIDE_ENV, "1");
    // The bridge inside is reached through a Unix socket (bridge::forward).
    let socket = crate::bridge::forward::socket_path(std::process::id());
    if let Some(addr) = foxglove {
        let host = rt.block_on(crate::bridge::forward::host_side(addr, socket.clone()))?;
        rt.spawn(host);
        cmd.env(crate::bridge::forward::SOCKET_ENV, &socket);
    }
    let mut child = cmd
        .spawn()
        .with_context(|| format!("cannot run {}", script.display()))?;
    // Ctrl-C reaches the whole process group; the launch inside stops the
    // nodes and exits, and this one waits for it instead of dying first.
    let status = rt.block_on(async {
        let _hold_sigint =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::interrupt());
        let _hold_sigterm =
            tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate());
        tokio::task::spawn_blocking(move || child.wait()).await
    })??;
    if foxglove.is_some() {
        let _ = std::fs::remove_file(&socket);
    }
    match status.code() {
        Some(0) => Ok(()),
        _ => bail!("the isolated launch ended with {}", describe(status)),
    }
}
