//! A newcomer's first run: the README's main job, run as the README writes
//! it (its `cargo run --release -- launch …` line, with the debug build of
//! this test and only `--out` moved to a scratch directory), must finish,
//! write its files, and log no ERROR and no WARN line: a clean run says
//! nothing alarming. The whole scenario runs (ramp_10deg, 60 s on the wall
//! clock, about 70 s with start-up), as the newcomer would see it. Wall
//! clock and the debug build: on a machine loaded far beyond its cores the
//! plant rightly reports late commands (ERROR `no command on
//! /cruise_controller/command for 0.5 s`), so this lives in the `dds` target
//! with its retries.

use crate::util::root;
use std::process::{Command, Stdio};

/// The arguments of the README's main-job line (after `cargo run --release --`).
fn readme_main_job() -> Vec<String> {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let line = readme
        .lines()
        .find(|l| l.starts_with("cargo run --release -- launch "))
        .expect("README.md shows `cargo run --release -- launch …`");
    line.split_whitespace().skip(4).map(String::from).collect()
}

/// The log lines of level ERROR or WARN: a node's (`[name] LEVEL …`, as the
/// launcher relays them), the launcher's own, or the command's `error:`.
fn alarming(log: &str) -> Vec<&str> {
    log.lines()
        .filter(|l| {
            let rest = match l.strip_prefix('[') {
                Some(r) => r.split_once("] ").map_or(r, |(_, m)| m),
                None => l,
            };
            let first = rest.split_whitespace().next().unwrap_or("");
            matches!(first, "ERROR" | "WARN" | "error:" | "warning:")
        })
        .collect()
}

#[test]
fn first_run_alarming_lines_are_found_where_the_launcher_relays_them() {
    let log = "launch: started plant_sim (pid 1)\n[plant_sim] INFO  up on domain 0\n\
               [cruise_controller] ERROR state_lost: no /joint_states for 0.51 s\n\
               [plant_sim] WARN  rustdds::discovery: x\n[terrain_pitch] INFO  WARN in a message is fine\n\
               error: the isolated launch ended with exit code 2\n";
    assert_eq!(
        alarming(log),
        vec![
            "[cruise_controller] ERROR state_lost: no /joint_states for 0.51 s",
            "[plant_sim] WARN  rustdds::discovery: x",
            "error: the isolated launch ended with exit code 2",
        ]
    );
}

#[test]
fn first_run_the_readme_main_job_logs_no_error_or_warn() {
    crate::util::require_private_network();
    let mut args = readme_main_job();
    assert_eq!(args.first().map(String::as_str), Some("launch"), "{args:?}");
    let out = std::env::temp_dir().join(format!("wl-first-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let i = args
        .iter()
        .position(|a| a == "--out")
        .expect("the main job names --out");
    args[i + 1] = out.display().to_string();
    let run = Command::new(env!("CARGO_BIN_EXE_wheel-loader"))
        .current_dir(root())
        .args(&args)
        // A domain of its own: the suite's other DDS tests run beside it.
        .env("ROS_DOMAIN_ID", crate::util::fresh_domain().to_string())
        .stdin(Stdio::null())
        .output()
        .expect("wheel-loader runs");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(run.status.success(), "the main job failed:\n{log}");
    for f in ["trace.csv", "summary.json", "plots/overview.svg"] {
        assert!(out.join(f).is_file(), "{f} not written:\n{log}");
    }
    let bad = alarming(&log);
    assert!(
        bad.is_empty(),
        "the main job logged:\n{}\n\nwhole log:\n{log}",
        bad.join("\n")
    );
    let _ = std::fs::remove_dir_all(&out);
}
