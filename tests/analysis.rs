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
    let fresh = read(out.join("analysis.json"));
    let shipped = read(root().join("docs/figures/analyze-analysis.json"));
    close(&fresh, &shipped, "analysis");
    doc_contains_the_output("docs/control.md", &["thesis-table"]);
    let _ = std::fs::remove_dir_all(&out);
}

/// The fit's steady states and two-state plant are the plant's: a settled
/// run of `wl_model::step` (simplified model) at the part-load point and on
/// the 10° ramp gives the speed and Δp the fit computes, and the linearised
/// full plant's hydraulic mode has the fit's natural frequency.
#[test]
fn plant_fit_figures_are_the_plant_steps_settled() {
    use wl_analysis::plant_fit::{self, Quantity};
    use wl_model::units::{deg_to_rad, kmh_to_mps, mps_to_kmh, pa_to_bar};
    let mut c = config();
    c.plant.plant.model = VehicleModel::Simplified;
    let p = &c.plant.plant;
    let dt = c.plant.step_s;
    let settle = |stroke: f64, rpm: f64, pitch_deg: f64| {
        let mut input = PlantInput::new(rpm_to_rad_s(rpm), stroke);
        input.pitch_rad = deg_to_rad(pitch_deg);
        let mut x = wl_model::PlantState::at_rest(p);
        x.engine_speed_rad_s = rpm_to_rad_s(rpm);
        x.governor_ref_rad_s = rpm_to_rad_s(rpm);
        x.governor_lagged_rad_s = rpm_to_rad_s(rpm);
        let mut u = input.clone();
        for k in 0..40_000 {
            u.stroke_cmd = stroke * (k as f64 * dt / 10.0).min(1.0);
            x = wl_model::step(p, &x, &u, dt).0;
        }
        x
    };
    // Part load on level ground: the speed and the pressure.
    let x = settle(0.8, 1000.0, 0.0);
    let run_kmh = mps_to_kmh(x.speed_mps);
    let fit_kmh = plant_fit::evaluate(
        p,
        &Quantity::SpeedKmh {
            stroke: 0.8,
            engine_rpm: 1000.0,
            half_displacement: false,
        },
    );
    assert!(
        (run_kmh - fit_kmh).abs() < 0.05,
        "0.8 / 1000 rpm: run {run_kmh:.3} km/h, fit {fit_kmh:.3} km/h"
    );
    let level = |kmh: f64, deg: f64| {
        plant_fit::evaluate(
            p,
            &Quantity::DpBar {
                speed_kmh: kmh,
                grade_deg: deg,
            },
        )
    };
    let (run_bar, fit_bar) = (pa_to_bar(x.dp_pa()), level(run_kmh, 0.0));
    assert!(
        (run_bar - fit_bar).abs() < 0.3,
        "level Δp at {run_kmh:.2} km/h: run {run_bar:.2} bar, fit {fit_bar:.2} bar"
    );
    // The 10° ramp at about 13 km/h: the stroke the fit says holds it.
    let s = plant_fit::steady_at_speed(p, kmh_to_mps(13.0), rpm_to_rad_s(2000.0), deg_to_rad(10.0));
    let x = settle(s.stroke, 2000.0, 10.0);
    let (run_kmh, run_bar) = (mps_to_kmh(x.speed_mps), pa_to_bar(x.dp_pa()));
    assert!(
        (run_kmh - 13.0).abs() < 0.1,
        "ramp at stroke {:.4}: run {run_kmh:.3} km/h, fit 13 km/h",
        s.stroke
    );
    let fit_bar = level(run_kmh, 10.0);
    assert!(
        (run_bar - fit_bar).abs() < 1.0,
        "ramp Δp: run {run_bar:.1} bar, fit {fit_bar:.1} bar"
    );
    // The hydraulic mode of the full linearised plant at 9.2 km/h: its two
    // slowest poles but the swash plate's (−1/τ), pressure and motor speed
    // (real at this point: the thesis's intermediate plant has ζ 1.17 too).
    let v = kmh_to_mps(9.2);
    let e = plant_fit::engine_for_speed(p, v, 0.8);
    let op = linear::equilibrium(p, v, e, dt).expect("reachable");
    let swash = -1.0 / p.pump.swash_time_constant_s;
    let mut poles: Vec<_> = linear::linearize(p, &op, dt)
        .poles()
        .into_iter()
        .filter(|s| (s.re - swash).abs() > 1e-3 || s.im.abs() > 1e-3)
        .collect();
    poles.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    assert!(poles.len() >= 2, "{poles:?}");
    let mode = (poles[0] * poles[1]).norm().sqrt();
    let wn = plant_fit::evaluate(
        p,
        &Quantity::NaturalFrequency {
            speed_kmh: 9.2,
            stroke_max: 0.8,
        },
    );
    assert!(
        (mode / wn - 1.0).abs() < 0.05,
        "hydraulic mode: linearised plant {mode:.3} rad/s, fit {wn:.3} rad/s"
    );
}

/// The fit finds sizes it is given: targets made from a plant with other
/// displacements, line volume and rolling resistance are fitted back from
/// the shipped plant's values.
#[test]
fn plant_fit_recovers_the_sizes_of_a_known_plant() {
    use wl_analysis::plant_fit::{self, Free};
    let c = config();
    let p = &c.plant.plant;
    let free = [
        Free::MotorDisplacement,
        Free::PumpDisplacement,
        Free::LineVolume,
        Free::RollingResistance,
    ];
    let mut known = p.clone();
    for (f, v) in free.iter().zip([420.0, 80.0, 3.0, 0.03]) {
        f.set(&mut known, v);
    }
    let mut targets = plant_fit::thesis_targets(&[("intermediate".into(), 9.2, 3.3)]);
    for t in &mut targets {
        t.value = plant_fit::evaluate(&known, &t.quantity);
    }
    let fit = plant_fit::fit(p, &targets, &free);
    for (f, before, after) in &fit.parameters {
        let want = f.get(&known);
        assert!(
            (after / want - 1.0).abs() < 1e-3,
            "{}: fitted {after} from {before}, the plant has {want}",
            f.key()
        );
    }
    assert!(fit.outcomes.iter().all(|o| o.met()), "{:?}", fit.outcomes);
    assert!(fit.cost < 1e-6, "cost {}", fit.cost);
}

/// docs/model.md's fit table is what `wheel-loader plant-fit` gives today.
#[test]
fn plant_fit_table_in_docs_model_is_in_step() {
    doc_contains_the_output("docs/model.md", &["plant-fit"]);
}

/// docs/control.md's inverse-fit table is the one config/fitted/inverse.yaml
/// gives (the runs rerun: the shipped inverse's and the overlay's figures),
/// and the fitted inverse meets the targets it was fitted to (the 29 s /
/// 25 s ramp, the level error at 5 and 15 km/h).
#[test]
fn inverse_fit_table_in_docs_control_is_the_overlays() {
    doc_contains_the_output(
        "docs/control.md",
        &["inverse-fit", "--from", "config/fitted/inverse.yaml"],
    );
    let text = std::fs::read_to_string(root().join("docs/control.md")).expect("readable");
    let begin = text.find("<!-- inverse-fit:").expect("the table's markers");
    let table = &text[begin..text.find("<!-- end inverse-fit -->").expect("its end")];
    // The targets are the rows with a tolerance; the last cell is the
    // fitted inverse's residual.
    let targets: Vec<&str> = table.lines().filter(|l| l.contains(" (± ")).collect();
    assert_eq!(targets.len(), 4, "{table}");
    for row in targets {
        assert!(
            !row.ends_with("(missed) |"),
            "the fitted inverse misses: {row}"
        );
    }
}

/// `doc` contains what `wheel-loader ARGS` prints (a generated table;
/// scripts/figures.sh regenerates it).
fn doc_contains_the_output(doc: &str, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_wheel-loader"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    let text = std::fs::read_to_string(root().join(doc)).expect("readable");
    assert!(
        text.contains(&*table),
        "{doc} must contain `wheel-loader {}` (scripts/figures.sh):\n{table}",
        args.join(" ")
    );
}

/// config/fitted/plant.yaml holds the joint fit's values (sizes and
/// rolling resistance, from the shipped plant) to three significant figures.
#[test]
fn plant_fit_overlay_holds_the_fitted_values() {
    let o = Command::new(env!("CARGO_BIN_EXE_wheel-loader"))
        .current_dir(root())
        .args(["plant-fit"])
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fitted = wl_params::MachineConfig::load_with(
        &root().join("config/iha_machine.yaml"),
        &[root().join("config/fitted/plant.yaml")],
    )
    .expect("the overlay loads");
    let table = String::from_utf8_lossy(&o.stdout);
    use wl_analysis::plant_fit::Free;
    for f in [
        Free::MotorDisplacement,
        Free::PumpDisplacement,
        Free::LineVolume,
        Free::RollingResistance,
    ] {
        // The fit's value is the table row's last bold cell.
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| `{}`", f.key())))
            .unwrap_or_else(|| panic!("no row for {}:\n{table}", f.key()));
        let cell = row.rsplit("**").nth(1).expect("a bold cell");
        let want: f64 = cell.parse().expect("a number");
        let have = f.get(&fitted.plant.plant);
        assert!(
            (have / want - 1.0).abs() < 5e-3,
            "{}: config/fitted/plant.yaml has {have}, the fit {want}",
            f.key()
        );
    }
}

/// Numbers equal to 1e-6 relative (the same code; only the last bits may
/// differ); `at` names the place in a failure.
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

/// The simulation summaries in docs/figures that docs/control.md's
/// generated tables read (thesis vs this project, Appendix C) are what the
/// code gives today: scripts/figures.sh regenerates them.
#[test]
fn figures_the_summaries_the_tables_read_are_todays() {
    let out = std::env::temp_dir().join(format!("wl-figures-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let bin = env!("CARGO_BIN_EXE_wheel-loader");
    let steep = "config/appendix_c/steep_efficiency.yaml";
    let unfiltered = "config/appendix_c/no_filters.yaml";
    let runs: [(&str, &str, &[&str]); 9] = [
        ("ramp_10deg-feedback", "ramp_10deg", &["--mode", "feedback"]),
        (
            "ramp_10deg-open_loop",
            "ramp_10deg",
            &["--mode", "open_loop"],
        ),
        (
            "ramp_10deg-feedback_ff",
            "ramp_10deg",
            &["--mode", "feedback_ff"],
        ),
        (
            "flat_steps-open_loop",
            "flat_steps",
            &["--mode", "open_loop"],
        ),
        ("flat_steps-feedback", "flat_steps", &["--mode", "feedback"]),
        ("appendix_c-shipped", "appendix_c", &[]),
        (
            "appendix_c-shipped_unfiltered",
            "appendix_c",
            &["--overlay", unfiltered],
        ),
        ("appendix_c-filtered", "appendix_c", &["--overlay", steep]),
        (
            "appendix_c-unfiltered",
            "appendix_c",
            &["--overlay", steep, "--overlay", unfiltered],
        ),
    ];
    for (stem, scn, extra) in runs {
        let dir = out.join(stem);
        let o = Command::new(bin)
            .current_dir(root())
            .arg("simulate")
            .arg(format!("config/scenarios/{scn}.yaml"))
            .args(extra)
            .arg("--out")
            .arg(&dir)
            .arg("--quiet")
            .output()
            .expect("runs");
        assert!(
            o.status.success(),
            "{stem}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        close(
            &read(dir.join("summary.json")),
            &read(root().join(format!("docs/figures/{stem}.summary.json"))),
            stem,
        );
    }
    doc_contains_the_output("docs/control.md", &["thesis-table", "--appendix-c"]);
    let _ = std::fs::remove_dir_all(&out);
}

fn read(p: std::path::PathBuf) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(&p).expect("readable")).expect("json")
}

/// The gain check's reduced plants (4 states) keep the margins of the full
/// linearisation (10 states), and the check's margin (Schur-Cohn on the
/// characteristic polynomial, gain raised step by step) is the one the
/// loop's frequency response shows: for the thesis's and the tuned gains
/// on both vehicle models, within 0.05 dB. This is what
/// `wl_control::stability::MIN_GAIN_MARGIN_DB` rests on.
#[test]
fn the_gain_checks_small_plants_keep_the_full_linearisations_margins() {
    use wl_analysis::gain_check;
    use wl_control::stability;
    let tuned = crate::util::tuned();
    let w_of = |ts: f64| linear::logspace(0.01, 0.95 * std::f64::consts::PI / ts, 2000);
    for model in [VehicleModel::Simplified, VehicleModel::Elaborated] {
        let mut c = config();
        c.plant.plant.model = model;
        let ts = c.cruise.period_s;
        let w = w_of(ts);
        let models = gain_check::region_models(
            &c.plant.plant,
            &c.cruise.params.regions,
            &c.optimizer.params,
            c.plant.step_s,
            ts,
        );
        for (i, m) in models.iter().enumerate() {
            let m = m.as_ref().expect("centre speed reachable");
            for (label, cc) in [("thesis", &c), ("tuned", &tuned)] {
                let g = cc.cruise.params.gains(i);
                let pid = linear::DiscretePid { gains: g, ts_s: ts };
                let loop_of = |f: &dyn Fn(f64) -> nalgebra::Complex<f64>| {
                    let l: Vec<_> = w.iter().map(|&wk| pid.feedback(wk) * f(wk)).collect();
                    linear::margins(&w, &l)
                        .gain_margin_db
                        .expect("a phase crossover")
                };
                let full = loop_of(&|wk| m.held.response(wk));
                let reduced = loop_of(&|wk| gain_check::response(&m.reduced, ts, wk));
                let check = stability::gain_margin_db(&m.reduced, &g, ts).expect("stable");
                eprintln!("{model:?} region {i} {label}: full {full:.3} dB, reduced {reduced:.3} dB, check {check:.3} dB");
                assert!((full - reduced).abs() < 0.05, "{model:?} {i} {label}");
                assert!((full - check).abs() < 0.05, "{model:?} {i} {label}");
            }
        }
    }
}
