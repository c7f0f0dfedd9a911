//! Wall time of the batch simulator as a user meets it: the whole
//! `wheel-loader simulate` process (start, parameters, run, trace.csv,
//! summary.json, plots) on the thesis ramp with both models, and a
//! `wheel-loader sweep` of 1000 runs. Prints figures beside the machine's
//! load average (a loaded machine stretches wall time; `valgrind --tool=
//! callgrind` on the same command counts instructions repeatably).
//!
//! `cargo bench --bench batch` (`-- --quick` for fewer repeats,
//! `-- --no-sweep` to skip the sweep). The runs write to the temporary
//! directory: put TMPDIR on a tmpfs to leave the disk out of the figures.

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

fn run<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S]) -> f64 {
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
    for (model, target_ms) in [("simplified", 20.0), ("elaborated", 50.0)] {
        // In line and with the outputs on a second thread, alternately, so
        // a change of load meets both alike.
        let argv = |threads: &'static str| {
            [
                "simulate",
                "config/scenarios/ramp_10deg.yaml",
                "--model",
                model,
                "--quiet",
                "--threads",
                threads,
                "--out",
                &out_s,
            ]
            .map(String::from)
        };
        let (one, two) = (argv("1"), argv("2"));
        run(&one); // warm the page cache
        let (mut w1, mut w2) = (Vec::new(), Vec::new());
        for _ in 0..repeats {
            w1.push(run(&one));
            w2.push(run(&two));
        }
        for (threads, mut w) in [(1, w1), (2, w2)] {
            w.sort_by(f64::total_cmp);
            let median = w[w.len() / 2];
            println!(
                "simulate ramp_10deg (60 s) --model {model} --threads {threads}: wall min {:.1} ms, median {:.1} ms ({:.0}x / {:.0}x real time; target < {target_ms} ms: {}), {repeats} runs, load {}",
                w[0] * 1e3,
                median * 1e3,
                60.0 / w[0],
                60.0 / median,
                if median * 1e3 < target_ms { "met" } else { "missed" },
                load()
            );
        }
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
