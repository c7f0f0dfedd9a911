//! The batch run's outputs as files: trace.csv reads back bit for bit, the
//! streamed `simulate` writes what the in-memory run computes, and
//! `sweep` (grid, random sample, shards and their merge, failed runs).

use crate::util::lockstep::{differences, Table};
use crate::util::{config, root, run_with, scenario};
use std::path::{Path, PathBuf};
use std::process::Command;
use wl_sim::Mode;

fn wheel_loader() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wheel-loader"));
    c.current_dir(root());
    c
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wl-batch-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn batch_trace_csv_reads_back_equal_to_the_values_written() {
    // Every sample of the plant step (1 ms) of the thesis ramp, with the
    // controller's terms: 60 000 rows of values from every column's range.
    let mut scn = scenario("ramp_10deg");
    scn.output_period_s = 0.001;
    let trace = run_with(&scn, &config(), Mode::FeedbackFf);
    assert_eq!(trace.samples.len(), 60_000);
    let mut csv = Vec::new();
    wl_sim::trace::write_csv(&trace, &mut csv).expect("writes");
    let text = String::from_utf8(csv).expect("utf-8");
    let (header, rows) = wl_sim::trace::parse_csv(&text).expect("parses");
    assert_eq!(header, wl_sim::trace::columns());
    assert_eq!(rows.len(), trace.samples.len());
    let mut fractional = 0;
    for (r, s) in rows.iter().zip(&trace.samples) {
        let want = wl_sim::trace::row(s);
        assert_eq!(bits(r), bits(&want), "row at t = {} s", s.state.t_s);
        fractional += want.iter().filter(|v| v.fract() != 0.0).count();
    }
    // The float path was exercised, not only the integer one.
    assert!(fractional > 1_000_000, "{fractional} fractional values");
}

#[test]
fn batch_simulate_streams_what_the_in_memory_run_computes() {
    // In line and with the outputs on a second thread: the same files.
    let mut c = config();
    c.plant.plant.model = wl_model::VehicleModel::Simplified;
    let scn = scenario("ramp_10deg");
    let trace = run_with(&scn, &c, Mode::FeedbackFf);
    let summary = wl_sim::summarize(&scn, &trace, "feedback_ff", "simplified");
    let mut written = Vec::new();
    for threads in ["1", "2"] {
        let out = scratch(&format!("stream-{threads}"));
        let st = wheel_loader()
            .args([
                "simulate",
                "config/scenarios/ramp_10deg.yaml",
                "--model",
                "simplified",
                "--quiet",
                "--threads",
                threads,
                "--out",
            ])
            .arg(&out)
            .status()
            .expect("runs");
        assert!(st.success());
        let file = Table::parse(&std::fs::read_to_string(out.join("trace.csv")).expect("trace"));
        assert_eq!(differences(&file, &Table::from_trace(&trace)), vec![]);
        // The same text the in-memory summary gives (serde_json's float
        // parsing is not exact, so text is compared, not parsed values).
        let json = std::fs::read_to_string(out.join("summary.json")).expect("json");
        assert_eq!(
            json,
            serde_json::to_string_pretty(&summary).expect("serialises") + "\n"
        );
        let mut files = vec![read(&out.join("trace.csv"))];
        let mut plots: Vec<_> = std::fs::read_dir(out.join("plots"))
            .expect("plots")
            .map(|e| e.expect("entry").path())
            .collect();
        plots.sort();
        assert_eq!(plots.len(), 6, "{plots:?}");
        files.extend(plots.iter().map(|p| read(p)));
        written.push(files);
        let _ = std::fs::remove_dir_all(&out);
    }
    assert!(
        written[0] == written[1],
        "--threads 1 and 2 wrote different files"
    );
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().expect("parent")).expect("dir");
    std::fs::write(path, text).expect("writes");
}

/// A 6 s climb onto a grade: short enough for the debug binary.
const SHORT: &str = "name: short\ndescription: a short climb\nduration_s: 6\nmode: feedback_ff\n\
terrain:\n  friction: 0.8\n  segments:\n    - {name: flat, length_m: 4, slope_deg: 0}\n    - {name: ramp, length_m: 40, slope_deg: 10}\n\
setpoint:\n  - {t_s: 0, speed_kmh: 9}\n";

/// A spec over [`SHORT`] in `dir` with these axis lines.
fn spec(dir: &Path, sample: &str, axes: &str) -> PathBuf {
    write(&dir.join("short.yaml"), SHORT);
    let p = dir.join("spec.yaml");
    let params = root().join("config/iha_machine.yaml");
    write(
        &p,
        &format!(
            "scenario: short.yaml\nparams: {}\nmodel: simplified\nsample: {sample}\n{axes}\n\
             plots:\n  - {{x: machine.vehicle.mass_kg, y: [peak_dp_bar, ramp.min_speed_kmh]}}\n",
            params.display()
        ),
    );
    p
}

fn sweep(args: &[&str]) -> std::process::Output {
    let mut c = wheel_loader();
    c.arg("sweep").args(args);
    if args.first() != Some(&"merge") {
        c.arg("--quiet");
    }
    c.output().expect("runs")
}

fn ok(o: &std::process::Output) {
    assert!(
        o.status.success(),
        "sweep failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// `runs.csv` of a sweep of `spec` into `out` (which must succeed).
fn swept(spec: &Path, out: &Path) -> String {
    ok(&sweep(&[
        spec.to_str().expect("utf-8"),
        "--out",
        out.to_str().expect("utf-8"),
    ]));
    String::from_utf8(read(&out.join("runs.csv"))).expect("utf-8")
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

const GRID: &str = "parameters:\n  - {name: machine.vehicle.mass_kg, values: [3500, 5000]}\n\
fields:\n  - {name: terrain.segments.ramp.slope_deg, range: [4, 12], steps: 3}";

#[test]
fn batch_sweep_sharded_and_merged_equals_unsharded() {
    let d = scratch("sweep-shards");
    let spec = spec(&d, "grid", GRID);
    let s = spec.to_str().expect("utf-8");
    let whole = d.join("whole");
    ok(&sweep(&[
        s,
        "--out",
        whole.to_str().expect("utf-8"),
        "--jobs",
        "2",
    ]));
    let csv = String::from_utf8(read(&whole.join("runs.csv"))).expect("utf-8");
    let t: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| t[0].iter().position(|c| *c == name).expect(name);
    assert_eq!(t.len(), 1 + 6, "a 2 x 3 grid");
    // The last axis varies fastest, every row ran.
    let grid: Vec<(&str, &str)> = t[1..]
        .iter()
        .map(|r| {
            (
                r[col("machine.vehicle.mass_kg")],
                r[col("scenario/terrain.segments.ramp.slope_deg")],
            )
        })
        .collect();
    assert_eq!(
        grid,
        [
            ("3500", "4"),
            ("3500", "8"),
            ("3500", "12"),
            ("5000", "4"),
            ("5000", "8"),
            ("5000", "12")
        ]
    );
    assert!(t[1..].iter().all(|r| r[col("status")] == "ok"));
    // The swept values reached the runs: a heavier machine on a steeper
    // grade needs more pressure.
    let dp = |i: usize| -> f64 { t[i][col("peak_dp_bar")].parse().expect("number") };
    assert!(
        dp(1) < dp(3) && dp(3) < dp(6),
        "{} {} {}",
        dp(1),
        dp(3),
        dp(6)
    );
    assert!(dp(1) < dp(4));
    let mut dirs = Vec::new();
    for k in 1..=4 {
        let o = d.join(format!("shard{k}"));
        ok(&sweep(&[
            s,
            "--out",
            o.to_str().expect("utf-8"),
            "--shard",
            &format!("{k}/4"),
            "--jobs",
            "1",
        ]));
        dirs.push(o);
    }
    // Shard 1 of 4 holds runs 0 and 4.
    let first = String::from_utf8(read(&dirs[0].join("runs.csv"))).expect("utf-8");
    let runs: Vec<&str> = first
        .lines()
        .skip(1)
        .map(|l| &l[..l.find(',').expect("comma")])
        .collect();
    assert_eq!(runs, ["0", "4"]);
    let merged = d.join("merged");
    // Shards in any order.
    let mut args: Vec<String> = vec!["merge".into()];
    args.extend(dirs.iter().rev().map(|p| p.display().to_string()));
    args.extend(["--out".into(), merged.display().to_string()]);
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(&sweep(&argv));
    for f in ["runs.csv", "runs.arrow"] {
        assert_eq!(
            read(&merged.join(f)),
            read(&whole.join(f)),
            "{f}: merged shards differ from the whole sweep"
        );
    }
    assert!(merged
        .join("plots/peak_dp_bar+ramp.min_speed_kmh_vs_machine.vehicle.mass_kg.svg")
        .exists());
    // A shard missing, or given twice, is refused by name.
    let o = sweep(&[
        "merge",
        &dirs[0].display().to_string(),
        &dirs[1].display().to_string(),
        "--out",
        &d.join("bad").display().to_string(),
    ]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("shards missing: 3/4, 4/4"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = sweep(&[
        "merge",
        &dirs[0].display().to_string(),
        &dirs[0].display().to_string(),
        "--out",
        &d.join("bad").display().to_string(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 1/4 is given twice"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn batch_sweep_a_failed_run_is_a_row_with_its_error() {
    let d = scratch("sweep-fail");
    // A negative mass is refused by the parameter reader, an empty ramp by
    // the scenario: two rows with their errors, the others run.
    let spec = spec(
        &d,
        "grid",
        "parameters:\n  - {name: machine.vehicle.mass_kg, values: [4000, -1]}\n\
         fields:\n  - {name: terrain.segments.ramp.length_m, values: [40, 0]}",
    );
    let out = d.join("out");
    let text = swept(&spec, &out);
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 4);
    assert!(rows[0].contains(",ok,"), "{}", rows[0]);
    for r in &rows[1..] {
        assert!(r.contains(",error,"), "{r}");
    }
    assert!(rows[2].contains("mass_kg"), "{}", rows[2]);
    let meta: serde_json::Value =
        serde_json::from_slice(&read(&out.join("sweep.json"))).expect("json");
    assert_eq!(meta["failed"], 3);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn batch_sweep_refuses_a_spec_that_names_what_does_not_exist() {
    let d = scratch("sweep-spec");
    for (axes, says) in [
        (
            "parameters:\n  - {name: machine.vehicle.mass_kgg, values: [1]}",
            "machine.vehicle.mass_kgg",
        ),
        (
            "fields:\n  - {name: terrain.segments.rampe.slope_deg, values: [1]}",
            "rampe",
        ),
        (
            "fields:\n  - {name: terrain.segments.ramp.name, values: [1]}",
            "not a number",
        ),
        (
            "parameters:\n  - {name: machine.vehicle.mass_kg, range: [1, 2]}",
            "a grid needs",
        ),
    ] {
        let spec = spec(&d, "grid", axes);
        let out = d.join("out");
        let o = sweep(&[
            spec.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ]);
        assert!(!o.status.success(), "{axes}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{axes}: {err}");
        assert!(!out.exists(), "{axes}: no results for a bad spec");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn batch_sweep_random_sample_repeats_with_its_seed_and_stays_in_range() {
    let d = scratch("sweep-random");
    let axes = "parameters:\n  - {name: machine.vehicle.mass_kg, range: [3500, 5000]}\n\
                fields:\n  - {name: terrain.segments.ramp.slope_deg, values: [5, 10]}";
    let spec = spec(&d, "{random: {runs: 5, seed: 11}}", axes);
    let mut tables = Vec::new();
    for k in 0..2 {
        let out = d.join(format!("out{k}"));
        ok(&sweep(&[
            spec.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
        ]));
        tables.push(read(&out.join("runs.csv")));
    }
    assert_eq!(tables[0], tables[1], "same seed, same runs");
    let text = String::from_utf8(tables.remove(0)).expect("utf-8");
    let masses: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).expect("mass").parse().expect("number"))
        .collect();
    assert_eq!(masses.len(), 5);
    assert!(
        masses.iter().all(|m| (3500.0..5000.0).contains(m)),
        "{masses:?}"
    );
    assert!(
        masses.windows(2).all(|w| w[0] != w[1]),
        "drawn, not repeated"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A node's parameter is swept where the shipped files set it (their
/// sections are `/**/cruise_controller`, so namespaced machines find them)
/// and reaches the run: the feedback's authority changes how the climb is
/// held. The shipped specs run (their first run each).
#[test]
fn batch_sweep_varies_a_node_parameter_the_shipped_files_set() {
    let d = scratch("sweep-node");
    let axes = "parameters:\n  - {name: machine.vehicle.mass_kg, values: [4000]}\n  \
                - {node: cruise_controller, name: feedback_authority, values: [0.02, 0.4]}";
    let spec = spec(&d, "grid", axes);
    let text = swept(&spec, &d.join("out"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let axis = header
        .iter()
        .position(|c| *c == "cruise_controller/feedback_authority")
        .unwrap_or_else(|| panic!("the node parameter's column: {header:?}"));
    let rest = |l: &str| -> Vec<String> {
        let mut v: Vec<String> = l.split(',').map(String::from).collect();
        v.remove(axis);
        v.remove(0); // the run's number
        v
    };
    let rows: Vec<Vec<String>> = lines.map(rest).collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert_ne!(rows[0], rows[1], "the authority changes the run: {text}");
    for s in ["ramp_monte_carlo", "ramp_grid"] {
        let out = d.join(s);
        let spec = root().join(format!("config/sweeps/{s}.yaml"));
        ok(&sweep(&[
            spec.to_str().expect("utf-8"),
            "--shard",
            "1/1000",
            "--out",
            out.to_str().expect("utf-8"),
        ]));
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Peak resident memory of process `pid` (`VmHWM`), bytes.
fn peak_rss_bytes(pid: u32) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The longest run allowed (24 h) at the finest output (1 ms: 86.4 million
/// rows) is accepted and streamed in bounded memory: it runs on with a peak
/// RSS far under 200 MB. Before, it asked for one 5.4 GB allocation at the
/// start and aborted. The debug binary is stopped after 10 s of wall time
/// (trace.csv goes to /dev/null through a symlink); the whole day, measured
/// by hand on the release binary, peaks at 9.1 MB (docs/measurements.md).
#[test]
fn batch_a_day_at_1_ms_output_streams_in_bounded_memory() {
    let dir = scratch("day");
    let scn = dir.join("day.yaml");
    write(
        &scn,
        &SHORT
            .replace("name: short", "name: day")
            .replace("duration_s: 6", "duration_s: 86400\noutput_period_s: 0.001"),
    );
    let out = dir.join("out");
    std::fs::create_dir_all(&out).expect("out");
    std::os::unix::fs::symlink("/dev/null", out.join("trace.csv")).expect("symlink");
    let mut child = wheel_loader()
        .args(["simulate", "--model", "simplified", "--quiet", "--out"])
        .arg(&out)
        .arg(&scn)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starts");
    let pid = child.id();
    let mut peak = 0;
    for _ in 0..20 {
        std::thread::sleep(std::time::Duration::from_millis(500));
        if let Some(st) = child.try_wait().expect("wait") {
            let mut err = String::new();
            use std::io::Read;
            let _ = child.stderr.take().map(|mut e| e.read_to_string(&mut err));
            panic!("the day's run ended within 10 s ({st}): {err}");
        }
        peak = peak.max(peak_rss_bytes(pid).unwrap_or(0));
    }
    let _ = child.kill();
    let _ = child.wait();
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "24 h at 1 ms output: peak RSS {:.1} MB after 10 s",
        peak as f64 / 1e6
    );
    assert!(peak > 0, "no VmHWM read");
    assert!(peak < 200_000_000, "peak RSS {peak} bytes");
}
