//! `PlantParams::with_step` only saves work: a prepared parameter set steps
//! bit for bit like one that was never prepared, at the prepared step size,
//! at another one, and after a time constant is changed.

use std::path::Path;
use wl_model::units::{deg_to_rad, rpm_to_rad_s};
use wl_model::{step, PlantInput, PlantParams, PlantState, VehicleModel};

/// The shipped machine as `wl-params` builds it (prepared for its step).
fn shipped() -> (PlantParams, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/iha_machine.yaml");
    let cfg = wl_params::MachineConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
    (cfg.plant.plant, cfg.plant.step_s)
}

/// The same parameters, never prepared.
fn unprepared(p: &PlantParams) -> PlantParams {
    PlantParams::new(
        p.model,
        p.engine.clone(),
        p.pump.clone(),
        p.motor.clone(),
        p.circuit.clone(),
        p.vehicle.clone(),
    )
}

/// Steps both parameter sets side by side through a climb with a moving
/// stroke command and checks every state and output is identical.
fn assert_same_run(a: &PlantParams, b: &PlantParams, dt: f64) {
    let (mut xa, mut xb) = (PlantState::at_rest(a), PlantState::at_rest(b));
    for k in 0..3000 {
        let t = k as f64 * dt;
        let mut u = PlantInput::new(rpm_to_rad_s(1800.0), (0.7 * t).sin());
        u.pitch_rad = deg_to_rad(8.0);
        let (na, oa) = step(a, &xa, &u, dt);
        let (nb, ob) = step(b, &xb, &u, dt);
        assert_eq!(na, nb, "state at step {k}");
        assert_eq!(oa, ob, "output at step {k}");
        (xa, xb) = (na, nb);
    }
}

#[test]
fn prepared_parameters_step_like_unprepared_ones() {
    for model in [VehicleModel::Simplified, VehicleModel::Elaborated] {
        let (mut prepared, dt) = shipped();
        prepared.model = model;
        let plain = unprepared(&prepared);
        assert_eq!(prepared, plain, "the cache is not part of equality");
        assert_same_run(&prepared, &plain, dt);
        // Another step size than the prepared one.
        assert_same_run(&prepared, &plain, 0.5 * dt);
        // Time constants changed after preparing.
        prepared.engine.governor_lag_s *= 2.0;
        prepared.pump.swash_time_constant_s *= 0.5;
        assert_same_run(&prepared, &unprepared(&prepared), dt);
    }
}
