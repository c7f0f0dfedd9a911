//! Wall time of the batch simulator as a user meets it: the whole
//! `wheel-loader simulate` process (start, parameters, run, trace.csv,
//! summary.json, plots) on the thesis ramp with both models, and a
//! `wheel-loader sweep` of 1000 runs. Prints figures beside the machine's
//! load average (a loaded machine stretches wall time; `valgrind --tool=
//! callgrind` on the same command counts instructions repeatably).
//!
//! `cargo bench --bench batch` (`-- --quick` for fewer repeats,
//! `-- --no-sweep` to skip the sweep).

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(args: &[&str]) -> f64 {
    let t = Instant::now();
    let st = Command::new(env!("CARGO_BIN_EXE_wheel-loader"))
        .current_dir(root())
        .args(args)
        .status()
        .expect("wheel-loader runs");
    assert!(st.success(), "wheel-loader {args:?} failed");
    t.elapsed().as_secs_f64()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let sweep = !args.iter().any(|a| a == "--no-sweep");
    let repeats = if quick { 5 } else { 21 };
    let out = std::env::temp_dir().join(format!("wl-bench-batch-{}", std::process::id()));
    let out_s = out.display().to_string();
    println!(
        "batch bench: {} cores, load average before {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        load()
    );
    for model in ["simplified", "elaborated"] {
        let argv = [
            "simulate",
            "config/scenarios/ramp_10deg.yaml",
            "--model",
            model,
            "--quiet",
            "--out",
            &out_s,
        ];
        run(&argv); // warm the page cache
        let mut w: Vec<f64> = (0..repeats).map(|_| run(&argv)).collect();
        w.sort_by(f64::total_cmp);
        let median = w[w.len() / 2];
        println!(
            "simulate ramp_10deg (60 s) --model {model}: wall min {:.1} ms, median {:.1} ms ({:.0}x / {:.0}x real time), {repeats} runs, load {}",
            w[0] * 1e3,
            median * 1e3,
            60.0 / w[0],
            60.0 / median,
            load()
        );
    }
    if sweep {
        let s = out.join("sweep");
        let t = run(&[
            "sweep",
            "config/sweeps/ramp_monte_carlo.yaml",
            "--quiet",
            "--out",
            &s.display().to_string(),
        ]);
        println!(
            "sweep ramp_monte_carlo (1000 runs of the 60 s ramp, simplified): wall {t:.2} s ({:.0} runs/s), load {}",
            1000.0 / t,
            load()
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
