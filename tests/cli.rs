//! The `wheel-loader` command as a user runs it.

use crate::util::root;
use std::process::Command;

fn wheel_loader() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wheel-loader"));
    c.current_dir(root());
    c
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("wl-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn simulate_writes_trace_summary_and_plots() {
    let out = scratch("sim");
    let st = wheel_loader()
        .args(["simulate", "config/scenarios/turn.yaml", "--quiet", "--out"])
        .arg(&out)
        .status()
        .expect("runs");
    assert!(st.success());
    let csv = std::fs::read_to_string(out.join("trace.csv")).expect("trace.csv");
    let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
    for col in [
        "t_s",
        "speed_mps",
        "setpoint_mps",
        "engine_speed_rad_s",
        "stroke",
        "dp_pa",
        "pitch_rad",
        "wheel_front_left_rad_s",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    // 30 s at the default 10 ms output period.
    assert_eq!(csv.lines().count(), 1 + 3000);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["scenario"], "turn");
    assert!(summary["distance_m"].as_f64().is_some_and(|d| d > 10.0));
    for svg in [
        "overview", "speed", "pressure", "stroke", "engine", "wheels",
    ] {
        let text = std::fs::read_to_string(out.join(format!("plots/{svg}.svg"))).expect("svg");
        assert!(
            text.starts_with("<svg") || text.starts_with("<?xml"),
            "{svg}.svg is not SVG"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_scenario_exits_2_naming_file_and_key() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).expect("dir");
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "name: bad\nduration_s: 10\nterrain:\n  segments:\n    - {length_m: -5, slope_deg: 3}\nsetpoint: [{t_s: 0, speed_kmh: 5}]\n").expect("write");
    let o = wheel_loader()
        .args(["simulate", "--quiet", "--out"])
        .arg(dir.join("o"))
        .arg(&bad)
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.yaml") && err.contains("terrain.segments[0].length_m"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_parameter_file_exits_2_naming_line_and_key() {
    let dir = scratch("badparams");
    std::fs::create_dir_all(&dir).expect("dir");
    let text = std::fs::read_to_string(root().join("config/iha_machine.yaml"))
        .expect("read")
        .replace("droop: 0.04", "droop: .inf");
    let p = dir.join("params.yaml");
    std::fs::write(&p, text).expect("write");
    let o = wheel_loader()
        .args([
            "simulate",
            "config/scenarios/turn.yaml",
            "--quiet",
            "--params",
        ])
        .arg(&p)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("params.yaml:")
            && err.contains("machine.engine.droop")
            && err.contains("finite"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_runs_every_mode_on_the_same_scenario() {
    let out = scratch("compare");
    let o = wheel_loader()
        .args([
            "compare",
            "config/scenarios/ramp_10deg.yaml",
            "--modes",
            "open_loop,feedback_ff",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).expect("json"))
            .expect("parses");
    let rows = rows.as_array().expect("rows");
    assert_eq!(rows.len(), 2);
    let dip = |i: usize| rows[i]["max_dip_on_grades_kmh"].as_f64().expect("dip");
    // The same table as the control tests see: feed-forward with feedback beats open loop.
    assert!(dip(1) < dip(0), "dips {} vs {}", dip(1), dip(0));
    assert!(out.join("compare.md").exists() && out.join("compare.svg").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn soak_scenario_writes_the_soak_schedule_and_simulate_traces_and_shades_its_faults() {
    let out = scratch("soak");
    std::fs::create_dir_all(&out).expect("scratch dir");
    let file = out.join("soak.yaml");
    let st = wheel_loader()
        .args([
            "soak-scenario",
            "--seed",
            "7",
            "--duration-s",
            "120",
            "--out",
        ])
        .arg(&file)
        .status()
        .expect("runs");
    assert!(st.success());
    let text = std::fs::read_to_string(&file).expect("written");
    assert_eq!(text, wl_sim::soak::random_scenario(7, 120.0));
    let st = wheel_loader()
        .arg("simulate")
        .arg(&file)
        .args(["--quiet", "--out"])
        .arg(&out)
        .status()
        .expect("runs");
    assert!(st.success());
    let csv = std::fs::read_to_string(out.join("trace.csv")).expect("trace.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).expect(n);
    let (inj, rep) = (col("faults_injected"), col("faults_reported"));
    let (mut injected, mut reported) = (0u32, 0u32);
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        injected |= v[inj].parse::<u32>().expect("injected bits");
        reported |= v[rep].parse::<u32>().expect("reported bits");
    }
    let scn = wl_sim::Scenario::parse(&text, "soak.yaml").expect("parses");
    let kinds = scn
        .faults
        .iter()
        .fold(0u32, |b, w| b | 1 << (w.kind as u32));
    assert_eq!(injected, kinds, "the windows' kinds, as in the scenario");
    assert!(kinds.count_ones() >= 3, "{kinds:b}");
    assert_ne!(reported, 0, "and reported");
    let svg = std::fs::read_to_string(out.join("plots/overview.svg")).expect("overview");
    assert!(svg.contains("fault state_loss"), "fault windows shaded");
    let st = wheel_loader()
        .args(["soak-scenario", "--duration-s", "-1"])
        .output()
        .expect("runs");
    assert_eq!(st.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&out);
}
