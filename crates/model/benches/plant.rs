//! One simulated second of each vehicle model at its default step, with the
//! shipped parameters and a climb that exercises the tire, valve and map
//! paths. Real-time factor = 1 s / measured time (stated in docs/measurements.md).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use wl_model::units::{deg_to_rad, rpm_to_rad_s};
use wl_model::{step, PlantInput, PlantParams, PlantState, VehicleModel};

fn params(model: VehicleModel) -> (PlantParams, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/iha_machine.yaml");
    let cfg = wl_params::MachineConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut p = cfg.plant.plant;
    p.model = model;
    (p, cfg.plant.step_s)
}

fn one_second(c: &mut Criterion) {
    for (name, model) in [
        ("simplified", VehicleModel::Simplified),
        ("elaborated", VehicleModel::Elaborated),
    ] {
        let (p, dt) = params(model);
        // Start from a moving machine on a 10° grade.
        let mut u = PlantInput::new(rpm_to_rad_s(1800.0), 0.8);
        u.pitch_rad = deg_to_rad(10.0);
        let mut x0 = PlantState::at_rest(&p);
        for _ in 0..5000 {
            x0 = step(&p, &x0, &u, dt).0;
        }
        let n = (1.0 / dt).round() as usize;
        c.bench_function(&format!("plant_1s_{name}_dt{}ms", dt * 1e3), |b| {
            b.iter(|| {
                let mut x = x0.clone();
                for _ in 0..n {
                    x = step(black_box(&p), &x, black_box(&u), dt).0;
                }
                x
            })
        });
    }
}

criterion_group!(benches, one_second);
criterion_main!(benches);
