//! Benchmark (not a timed test): wall time of the 60 s `ramp_10deg` run in
//! lockstep through the four release nodes (`wheel-loader launch
//! --lockstep`), 6000 control periods, each crossing plant → optimiser →
//! controller → plant over DDS. Prints the plant's own figure (first state
//! out to the last command in, from its log) and the whole launch's (start
//! of the processes, graph matching and writing the outputs included).
//! Target: under 5 s for the run. Beside it the same run composed
//! (`launch --composed`: the four cores in one process, messages in memory,
//! every topic still on DDS; target: under 1 s for the whole launch), and
//! through the four cores in memory with no DDS at all
//! (`wl_node_core::composed::NodeSet`): the floor the nodes' logic sets.
//!
//! `scripts/in-netns cargo bench --bench lockstep [-- --runs N]`

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    wl_node::require_private_network()?;
    let mut runs = 3;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        if a == "--runs" {
            runs = it
                .next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| anyhow::anyhow!("--runs needs a number"))?;
        }
    }
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("wl-bench-lockstep-{}", std::process::id()));
    let multi = launch_runs(&root, &out, runs, &[])?;
    let composed = launch_runs(&root, &out, runs, &["--composed"])?;
    let mut in_memory = (0..runs)
        .map(|_| in_memory_s(&root))
        .collect::<anyhow::Result<Vec<f64>>>()?;
    in_memory.sort_by(f64::total_cmp);
    let m = in_memory[in_memory.len() / 2];
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "ramp_10deg, 60 s in lockstep (median of {runs}; load average {}):",
        load.trim()
    );
    println!(
        "  four processes over DDS: {:.3} s (target < 5 s: {}), whole launch {:.2} s",
        multi.0,
        if multi.0 < 5.0 { "met" } else { "missed" },
        multi.1
    );
    println!(
        "  composed, one process (in memory, every topic on DDS): {:.3} s, whole launch {:.2} s (target < 1 s for the launch: {})",
        composed.0,
        composed.1,
        if composed.1 < 1.0 { "met" } else { "missed" }
    );
    println!("  the four cores in memory, no DDS: {m:.3} s");
    let _ = std::fs::remove_dir_all(&out);
    Ok(())
}

/// `runs` launches of ramp_10deg in lockstep with `extra` options: the
/// median (plant's lockstep figure, whole launch), each run printed.
fn launch_runs(
    root: &std::path::Path,
    out: &std::path::Path,
    runs: usize,
    extra: &[&str],
) -> anyhow::Result<(f64, f64)> {
    let mut figures = Vec::new();
    for run in 0..runs {
        let t0 = Instant::now();
        let mut child = Command::new(env!("CARGO_BIN_EXE_wheel-loader"))
            .current_dir(root)
            .args(["launch", "--lockstep"])
            .args(extra)
            .args(["--scenario", "config/scenarios/ramp_10deg.yaml"])
            .arg("--out")
            .arg(out)
            .env("ROS_DOMAIN_ID", "96")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()?;
        let mut log = String::new();
        if let Some(mut e) = child.stderr.take() {
            e.read_to_string(&mut log)?;
        }
        let st = child.wait()?;
        let total = t0.elapsed().as_secs_f64();
        if !st.success() {
            anyhow::bail!("launch failed:\n{log}");
        }
        let line = log
            .lines()
            .find(|l| l.contains("lockstep:") && l.contains("periods in"))
            .ok_or_else(|| anyhow::anyhow!("no lockstep figure in the plant's log:\n{log}"))?;
        let wall: f64 = line
            .split("periods in ")
            .nth(1)
            .and_then(|r| r.split(" s wall").next())
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| anyhow::anyhow!("cannot read {line:?}"))?;
        println!(
            "run {} {extra:?}: lockstep {wall:.3} s ({line}); whole launch {total:.2} s",
            run + 1
        );
        figures.push((wall, total));
    }
    figures.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(figures[figures.len() / 2])
}

/// Wall time of ramp_10deg in lockstep through the four cores in memory.
fn in_memory_s(root: &std::path::Path) -> anyhow::Result<f64> {
    let config = wl_params::MachineConfig::load(&root.join("config/iha_machine.yaml"))?;
    let path = root.join("config/scenarios/ramp_10deg.yaml");
    let scenario = wl_sim::Scenario::parse(&std::fs::read_to_string(&path)?, "ramp_10deg.yaml")?;
    let run = wl_node_core::RunConfig {
        mode: scenario.mode,
        config,
        scenario,
        scripted: true,
        lockstep: true,
        lockstep_operator: wl_params::LockstepOperator::Scenario,
    };
    let t0 = Instant::now();
    let mut set = wl_node_core::composed::NodeSet::new(run);
    set.start(std::time::Duration::ZERO);
    set.tick(std::time::Duration::ZERO);
    let said = set.drain().count();
    let s = t0.elapsed().as_secs_f64();
    if !set.plant.finished() {
        anyhow::bail!("the in-memory run did not finish");
    }
    println!("in memory: {s:.3} s, {said} messages and records");
    Ok(s)
}
