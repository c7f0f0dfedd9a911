//! `wheel-loader analyze` and the linearisation under it.

use crate::util::{config, root};
use std::process::Command;
use wl_analysis::linear;
use wl_model::units::rpm_to_rad_s;
use wl_model::{PlantInput, VehicleModel};

#[test]
fn linear_model_predicts_the_nonlinear_steady_gain() {
    let mut c = config();
    c.plant.plant.model = VehicleModel::Simplified;
    let p = &c.plant.plant;
    let dt = c.plant.step_s;
    let op = linear::equilibrium(p, 2.5, rpm_to_rad_s(1100.0), dt).expect("9 km/h is reachable");
    let lin = linear::linearize(p, &op, dt);
    // The nonlinear plant's speed change for +0.01 stroke, settled.
    let speed_at = |stroke: f64| {
        let input = PlantInput::new(rpm_to_rad_s(1100.0), stroke);
        let mut x = op.state.clone();
        for _ in 0..60_000 {
            x = wl_model::step(p, &x, &input, dt).0;
        }
        p.vehicle.wheel_radius_m * x.wheel_speed_rad_s.iter().sum::<f64>() / 4.0
    };
    let s0 = op.input.stroke_cmd;
    let nonlinear = (speed_at(s0 + 0.005) - speed_at(s0 - 0.005)) / 0.01;
    // Central differences on both sides: the gains agree within 2 %.
    assert!(
        (lin.dc_gain() / nonlinear - 1.0).abs() < 0.02,
        "linear {} vs nonlinear {nonlinear} m/s per stroke",
        lin.dc_gain()
    );
    // And the slow poles are stable.
    assert!(lin.poles().iter().all(|s| s.re < 0.0), "{:?}", lin.poles());
}

#[test]
fn analyze_reports_margins_and_step_metrics_beside_the_thesis() {
    let out = std::env::temp_dir().join(format!("wl-analyze-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_wheel-loader"))
        .current_dir(root())
        .args(["analyze", "--model", "simplified", "--out"])
        .arg(&out)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).expect("json"))
            .expect("parses");
    let regions = v.as_array().expect("array");
    assert_eq!(regions.len(), 3);
    let thesis = [(5.87, 2.28), (6.4, 1.04), (19.5, 0.996)];
    for (k, (r, (os, st))) in regions.iter().zip(thesis).enumerate() {
        assert_eq!(r["thesis_step"][0].as_f64(), Some(os));
        assert_eq!(r["thesis_step"][1].as_f64(), Some(st));
        // Table 4 as a parallel PID has the thesis's closed-loop zeros.
        let zerr = r["zeros_max_error"].as_f64().expect("zeros");
        assert!(zerr < 1e-3, "{}: zeros off by {zerr}", r["region"]);
        // The plant recovered from the thesis's poles reproduces its step
        // figures: low and intermediate within 0.5 %-points and 0.05 s. In
        // the high region the published poles give 22.7 % / 0.87 s against
        // the figure's 19.5 % / 0.996 s (docs/control.md): we match the poles.
        let tp = &r["thesis_plant"];
        let f = |m: &str, key: &str| tp[m][key].as_f64().expect("step metric");
        assert!(tp["consistency"].as_f64().is_some_and(|c| c < 1e-3), "{tp}");
        assert!(
            (f("step", "overshoot_percent") - f("step_of_published_poles", "overshoot_percent"))
                .abs()
                < 0.05,
            "{tp}"
        );
        if k < 2 {
            assert!((f("step", "overshoot_percent") - os).abs() < 0.5, "{tp}");
            assert!(
                (f("step", "settling_time_2pct_s") - st).abs() < 0.05,
                "{tp}"
            );
        }
        let pm = r["margins"]["phase_margin_deg"]
            .as_f64()
            .expect("phase margin");
        let gm = r["margins"]["gain_margin_db"]
            .as_f64()
            .expect("gain margin");
        // The Table 4 gains must give a stable loop on this plant.
        assert!(
            pm > 0.0 && gm > 0.0,
            "{}: PM {pm}°, GM {gm} dB",
            r["region"]
        );
        assert!(r["step"]["settling_time_2pct_s"]
            .as_f64()
            .is_some_and(|t| t > 0.0 && t < 10.0));
        assert!(!r["closed_loop_poles"].as_array().expect("poles").is_empty());
    }
    for f in [
        "analysis.md",
        "step.svg",
        "bode_low.svg",
        "bode_intermediate.svg",
        "bode_high.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// docs/control.md's thesis-vs-project table is what `thesis-table` builds
/// from docs/figures, and docs/figures' analysis is what `analyze` gives
/// today (scripts/figures.sh regenerates both).
#[test]
fn analyze_the_thesis_vs_project_table_is_in_step_with_the_figures() {
    let out = std::env::temp_dir().join(format!("wl-thesis-table-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let bin = env!("CARGO_BIN_EXE_wheel-loader");
    let o = Command::new(bin)
        .current_dir(root())
        .args(["analyze", "--model", "simplified", "--out"])
        .arg(&out)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |p: std::path::PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(&p).expect("readable")).expect("json")
    };
    let fresh = read(out.join("analysis.json"));
    let shipped = read(root().join("docs/figures/analyze-analysis.json"));
    // Numbers equal to 1e-6 relative (the same code; only the last bits may differ).
    fn close(a: &serde_json::Value, b: &serde_json::Value, at: &str) {
        match (a, b) {
            (serde_json::Value::Number(x), serde_json::Value::Number(y)) => {
                let (x, y) = (
                    x.as_f64().unwrap_or(f64::NAN),
                    y.as_f64().unwrap_or(f64::NAN),
                );
                assert!(
                    (x - y).abs() <= 1e-6 * x.abs().max(y.abs()).max(1e-9),
                    "{at}: {x} here, {y} in docs/figures: run scripts/figures.sh"
                );
            }
            (serde_json::Value::Array(x), serde_json::Value::Array(y)) => {
                assert_eq!(x.len(), y.len(), "{at}");
                for (i, (x, y)) in x.iter().zip(y).enumerate() {
                    close(x, y, &format!("{at}[{i}]"));
                }
            }
            (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
                assert_eq!(
                    x.len(),
                    y.len(),
                    "{at}: keys differ: run scripts/figures.sh"
                );
                for (k, v) in x {
                    close(v, &y[k], &format!("{at}.{k}"));
                }
            }
            (x, y) => assert_eq!(x, y, "{at}: run scripts/figures.sh"),
        }
    }
    close(&fresh, &shipped, "analysis");
    let o = Command::new(bin)
        .current_dir(root())
        .args(["thesis-table"])
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    let doc = std::fs::read_to_string(root().join("docs/control.md")).expect("readable");
    assert!(
        doc.contains(&*table),
        "docs/control.md must contain `wheel-loader thesis-table` (scripts/figures.sh):\n{table}"
    );
    let _ = std::fs::remove_dir_all(&out);
}
