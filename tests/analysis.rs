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
    for (r, (os, st)) in regions.iter().zip(thesis) {
        assert_eq!(r["thesis_step"][0].as_f64(), Some(os));
        assert_eq!(r["thesis_step"][1].as_f64(), Some(st));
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
