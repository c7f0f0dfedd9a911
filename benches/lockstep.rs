//! Benchmark (not a timed test): wall time of the 60 s `ramp_10deg` run in
//! lockstep through the four release nodes (`wheel-loader launch
//! --lockstep`), 6000 control periods, each crossing plant → optimiser →
//! controller → plant over DDS. Prints the plant's own figure (first state
//! out to the last command in, from its log) and the whole launch's (start
//! of the processes, graph matching and writing the outputs included).
//! Target: under 5 s for the run.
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
    let mut figures = Vec::new();
    for run in 0..runs {
        let t0 = Instant::now();
        let mut child = Command::new(env!("CARGO_BIN_EXE_wheel-loader"))
            .current_dir(&root)
            .args([
                "launch",
                "--lockstep",
                "--scenario",
                "config/scenarios/ramp_10deg.yaml",
            ])
            .arg("--out")
            .arg(&out)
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
            "run {}: lockstep {wall:.3} s ({line}); whole launch {total:.2} s",
            run + 1
        );
        figures.push((wall, total));
    }
    figures.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (w, t) = figures[figures.len() / 2];
    println!(
        "ramp_10deg, 60 s in lockstep through the four nodes: median {w:.3} s (target < 5 s: {}), whole launch {t:.2} s; load average {}",
        if w < 5.0 { "met" } else { "missed" },
        std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim()
    );
    let _ = std::fs::remove_dir_all(&out);
    Ok(())
}
