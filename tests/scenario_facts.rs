//! The plant held to the five facts of docs/model.md and to the
//! physics the thesis describes (flow balance, traction loss, turning).

use crate::util::{config, run, run_with, scenario, tuned, MODELS};
use wl_model::units::*;
use wl_model::*;
use wl_sim::{summarize, Mode};

/// Least-squares line through (x, y): returns R².
fn r_squared(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    sxy * sxy / (sxx * syy)
}

/// Steady speed (km/h) with fixed commands on level ground.
fn steady_kmh(p: &PlantParams, rpm: f64, stroke: f64, setting: MotorSetting) -> f64 {
    let mut x = PlantState::at_rest(p);
    let mut u = PlantInput::new(rpm_to_rad_s(rpm), stroke);
    u.motor_setting = setting;
    for _ in 0..40_000 {
        x = step(p, &x, &u, 1e-3).0;
    }
    mps_to_kmh(x.speed_mps)
}

fn plant(model: VehicleModel) -> PlantParams {
    let mut p = config().plant.plant;
    p.model = model;
    p
}

#[test]
fn fact1_speed_is_almost_linear_in_stroke_at_1200_rpm() {
    let scn = scenario("static_rpm_1200");
    for model in MODELS {
        let s = summarize(&scn, &run(&scn, model, Mode::Fixed, 1e-3), "fixed", "");
        let pts: Vec<(f64, f64)> = s
            .phases
            .iter()
            .filter_map(|p| p.stroke_percent_cmd.map(|c| (c, p.steady_speed_kmh)))
            .filter(|(c, _)| *c >= 10.0)
            .collect();
        let (x, y): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        let r2 = r_squared(&x, &y);
        // Thesis fig. 36 calls it "almost linear"; Table 2's poor efficiency
        // below 30 % stroke bends the low end, so R² ≥ 0.99, not 1.
        assert!(r2 >= 0.99, "{model:?}: R² = {r2}, points {pts:?}");
        assert!(
            y.windows(2).all(|w| w[1] > w[0]),
            "{model:?}: speed must rise with stroke: {y:?}"
        );
    }
}

#[test]
fn fact2_speed_is_almost_linear_in_engine_speed_at_60_percent() {
    let scn = scenario("static_stroke_60");
    for model in MODELS {
        let s = summarize(&scn, &run(&scn, model, Mode::Fixed, 1e-3), "fixed", "");
        let (x, y): (Vec<f64>, Vec<f64>) = s
            .phases
            .iter()
            .filter_map(|p| p.engine_rpm_cmd.map(|c| (c, p.steady_speed_kmh)))
            .unzip();
        let r2 = r_squared(&x, &y);
        // Only droop and the mild speed dependence of Table 1 bend it.
        assert!(r2 >= 0.999, "{model:?}: R² = {r2}, speeds {y:?}");
        assert_eq!(x.len(), 12);
    }
}

#[test]
fn fact3_nine_kmh_at_80_percent_and_1000_rpm() {
    for model in MODELS {
        let v = steady_kmh(&plant(model), 1000.0, 0.8, MotorSetting::Full);
        // Thesis 2.12.1: "about 9 km/h"; ±0.5 km/h is the reading accuracy of fig. 18.
        assert!((v - 9.0).abs() < 0.5, "{model:?}: {v} km/h");
    }
}

#[test]
fn fact4_top_speed_25_kmh_full_and_50_kmh_half_displacement() {
    for model in MODELS {
        let p = plant(model);
        let full = steady_kmh(&p, 2200.0, 1.0, MotorSetting::Full);
        // Thesis: "about 25 km/h"; ±1 km/h (4 %).
        assert!(
            (full - 25.0).abs() < 1.0,
            "{model:?}: full displacement {full} km/h"
        );
        let half = steady_kmh(&p, 2200.0, 1.0, MotorSetting::Half);
        // Thesis: 50 km/h at half displacement "if power allows"; ±5 %.
        assert!(
            (half - 50.0).abs() < 2.5,
            "{model:?}: half displacement {half} km/h"
        );
    }
}

#[test]
fn fact5_pressure_climbs_from_about_20_to_about_250_bar_on_the_ramp() {
    let scn = scenario("ramp_10deg");
    // A plant fact, read with a controller that has margin on this plant:
    // with the thesis's gains the simplified model limit-cycles on the
    // ramp (182-305 bar, docs/control.md "Tuned gains").
    for model in MODELS {
        let mut c = tuned();
        c.plant.plant.model = model;
        let trace = run_with(&scn, &c, Mode::Feedback);
        let s = summarize(&scn, &trace, "feedback", "");
        let ramp = &s.segments[1];
        let (entry, exit) = (
            ramp.entry_s.expect("reaches the ramp"),
            ramp.exit_s.expect("climbs the ramp"),
        );
        let dp_at = |t: f64| {
            trace
                .samples
                .iter()
                .find(|x| x.state.t_s >= t)
                .map(|x| pa_to_bar(x.state.dp_pa()))
                .expect("sample")
        };
        let flat = dp_at(entry - 2.0);
        let climbing = dp_at(0.5 * (entry + exit));
        // "≈ 20 bar" on the flat: rolling resistance alone; 15-35 bar.
        assert!((15.0..35.0).contains(&flat), "{model:?}: flat {flat} bar");
        // "≈ 250 bar" on the ramp (fig. 35); ±10 %.
        assert!(
            (climbing - 250.0).abs() < 25.0,
            "{model:?}: ramp {climbing} bar"
        );
        // "within ~2 s" of the ramp entry it is most of the way up.
        assert!(
            dp_at(entry + 2.5) > 200.0,
            "{model:?}: {} bar 2.5 s after entry",
            dp_at(entry + 2.5)
        );
    }
}

/// Steps the plant directly and checks line A's balance at every step:
/// pump = motors + leakage + relief − charge + compressibility.
fn check_flow_balance(
    p: &PlantParams,
    inputs: &dyn Fn(f64) -> PlantInput,
    seconds: f64,
) -> (f64, bool) {
    let dt = 1e-3;
    let mut x = PlantState::at_rest(p);
    let (mut worst, mut relief_seen) = (0.0f64, false);
    for k in 0..(seconds / dt) as usize {
        let u = inputs(k as f64 * dt);
        let (nx, o) = step(p, &x, &u, dt);
        let cap = p.circuit.line_capacitance_m3_pa();
        // Compressibility from the states themselves, not from the output.
        let compress = cap * (nx.p_a_pa - x.p_a_pa) / dt;
        let motors: f64 = o.q_motor_a_m3_s.iter().sum();
        let residual = o.q_pump_a_m3_s - motors - o.q_leak_a_m3_s - o.q_relief_a_m3_s
            + o.q_charge_a_m3_s
            - compress;
        let scale = o.q_pump_a_m3_s.abs().max(motors.abs()).max(1e-4);
        worst = worst.max(residual.abs() / scale);
        relief_seen |= o.relief_open;
        x = nx;
    }
    (worst, relief_seen)
}

#[test]
fn flow_balances_at_every_step_including_relief_and_braking() {
    for model in MODELS {
        for loss in [
            VolumetricLoss::EfficiencyMaps,
            VolumetricLoss::LumpedLeakage,
        ] {
            let mut p = plant(model);
            p.circuit.volumetric_loss = loss;
            // Full stroke at once (relief opens), then a cut to 10 % (the
            // motors drive the pump: line B becomes high), then uphill.
            let profile = |t: f64| {
                let mut u = PlantInput::new(rpm_to_rad_s(1800.0), if t < 8.0 { 1.0 } else { 0.1 });
                u.pitch_rad = if t > 12.0 { deg_to_rad(10.0) } else { 0.0 };
                u
            };
            let (worst, relief) = check_flow_balance(&p, &profile, 16.0);
            // The implicit valve solve closes the balance to rounding: 1e-9 of the flow.
            assert!(
                worst < 1e-9,
                "{model:?} {loss:?}: worst relative residual {worst}"
            );
            assert!(
                relief,
                "{model:?} {loss:?}: the test must open the relief valve"
            );
        }
    }
}

#[test]
fn pressure_stays_between_charge_and_relief_plus_override() {
    let p = plant(VehicleModel::Elaborated);
    let mut x = PlantState::at_rest(&p);
    let u = PlantInput::new(rpm_to_rad_s(2200.0), 1.0);
    let mut max_dp = 0.0f64;
    for _ in 0..5000 {
        x = step(&p, &x, &u, 1e-3).0;
        max_dp = max_dp.max(x.dp_pa());
        // The charge circuit holds both lines near charge pressure from below.
        assert!(x.p_b_pa > p.circuit.charge_pressure_pa - bar_to_pa(1.0));
    }
    // Relief override at full pump flow: Q/gain = 2.5e-3 m³/s / 20 L/min/bar ≈ 7.6 bar.
    let override_bar = pa_to_bar(max_dp) - pa_to_bar(p.circuit.relief_pressure_pa);
    assert!(
        (0.0..10.0).contains(&override_bar),
        "relief override {override_bar} bar"
    );
}

#[test]
fn one_wheel_on_ice_takes_the_flow_and_stalls_the_machine() {
    let scn = scenario("traction_loss");
    let trace = run(&scn, VehicleModel::Elaborated, Mode::Fixed, 1e-3);
    let before = trace
        .samples
        .iter()
        .find(|s| s.state.t_s >= 3.0)
        .expect("sample");
    let end = trace.samples.last().expect("samples");
    // Before the patch the machine climbs at several km/h with all wheels turning together.
    assert!(mps_to_kmh(before.state.speed_mps) > 5.0);
    let w = end.state.wheel_speed_rad_s;
    let others = (w[1] + w[2] + w[3]) / 3.0;
    // At the end the icy wheel spins: it takes (nearly) all the flow.
    assert!(w[0] > 5.0 * others.abs().max(0.1), "wheel speeds {w:?}");
    // And the machine has stalled on the grade.
    assert!(
        mps_to_kmh(end.state.speed_mps).abs() < 1.0,
        "final speed {} km/h",
        mps_to_kmh(end.state.speed_mps)
    );
    // The shared pressure is what the icy wheel can hold: far below the ~140 bar the grade needs.
    assert!(
        pa_to_bar(end.state.dp_pa()) < 100.0,
        "Δp {} bar",
        pa_to_bar(end.state.dp_pa())
    );
}

#[test]
fn turning_divides_the_flow_outer_wheels_faster() {
    let scn = scenario("turn");
    let trace = run(&scn, VehicleModel::Elaborated, Mode::Fixed, 1e-3);
    let end = trace.samples.last().expect("samples");
    let w = end.state.wheel_speed_rad_s;
    // Left turn: right wheels are outer.
    assert!(w[1] > w[0] && w[3] > w[2], "wheel speeds {w:?}");
    let p = plant(VehicleModel::Elaborated);
    let (ratios, _) = wheel_speed_ratios(&p, deg_to_rad(30.0));
    // Wheel speeds follow the kinematic radii within 2 % (small slip differences).
    for i in 0..4 {
        let expected = ratios[i] / ratios[0];
        let got = w[i] / w[0];
        assert!(
            (got / expected - 1.0).abs() < 0.02,
            "wheel {i}: ratio {got} vs kinematic {expected}"
        );
    }
    // The machine turns: heading changes.
    assert!(end.state.yaw_rad > 0.5, "yaw {}", end.state.yaw_rad);
}

#[test]
fn halving_the_step_changes_the_ramp_speed_trace_by_under_half_a_percent() {
    let scn = scenario("ramp_10deg");
    for model in MODELS {
        let a = run(&scn, model, Mode::FeedbackFf, 1e-3);
        let b = run(&scn, model, Mode::FeedbackFf, 5e-4);
        assert_eq!(a.samples.len(), b.samples.len());
        let vmax = a
            .samples
            .iter()
            .map(|s| s.state.speed_mps.abs())
            .fold(0.0, f64::max);
        let worst = a
            .samples
            .iter()
            .zip(&b.samples)
            .map(|(x, y)| (x.state.speed_mps - y.state.speed_mps).abs())
            .fold(0.0, f64::max);
        // Largest pointwise difference, relative to the trace's peak speed.
        assert!(
            worst / vmax < 0.005,
            "{model:?}: {:.4} %",
            100.0 * worst / vmax
        );
    }
}

#[test]
fn plant_is_deterministic_bit_for_bit() {
    let scn = scenario("ramp_10deg");
    let a = run(&scn, VehicleModel::Elaborated, Mode::FeedbackFf, 1e-3);
    let b = run(&scn, VehicleModel::Elaborated, Mode::FeedbackFf, 1e-3);
    for (x, y) in a.samples.iter().zip(&b.samples) {
        assert_eq!(x.state.speed_mps.to_bits(), y.state.speed_mps.to_bits());
        assert_eq!(x.state.p_a_pa.to_bits(), y.state.p_a_pa.to_bits());
    }
}

/// The pump's pressure cut-off (pressure compensator): a machine held at
/// full stroke against a 13° grade it cannot climb from standstill (Table
/// 3's breakaway efficiency) keeps the relief open for under 2 s, then the
/// compensator holds the pressure below the relief; without it (cut-off set
/// above the relief) the relief stays open the whole 20 s, 16 kW into heat.
#[test]
fn a_machine_stalled_on_13_degrees_has_the_relief_open_under_2_s() {
    let relief_open_s = |cutoff: bool| {
        let mut p = plant(VehicleModel::Elaborated);
        if !cutoff {
            p.pump.cutoff_pressure_pa = 2.0 * p.circuit.relief_pressure_pa;
        }
        let mut x = PlantState::at_rest(&p);
        let mut u = PlantInput::new(rpm_to_rad_s(1500.0), 1.0);
        u.pitch_rad = deg_to_rad(13.0);
        let (mut open, mut moved) = (0.0, 0.0f64);
        for _ in 0..20_000 {
            let (n, o) = step(&p, &x, &u, 1e-3);
            if o.relief_open {
                open += 1e-3;
            }
            moved = moved.max(n.distance_m.abs());
            x = n;
        }
        assert!(!x.engine_stalled, "cutoff {cutoff}: engine stalled");
        (open, moved, pa_to_bar(x.dp_pa()))
    };
    let (with, moved, dp) = relief_open_s(true);
    assert!(with < 2.0, "relief open {with} s with the cut-off");
    assert!(dp < 350.0, "held at {dp} bar");
    assert!(moved < 1.0, "the machine must stand: moved {moved} m");
    let (without, _, _) = relief_open_s(false);
    assert!(
        without > 15.0,
        "relief open {without} s without the cut-off"
    );
}
