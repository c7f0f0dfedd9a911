//! Scratch
use wl_model::units::*;
use wl_model::*;

fn plant(model: &str) -> PlantParams {
    let f = wl_params::ParamFile::load(&wl_system_tests::machine_yaml()).unwrap();
    let p = f.for_node("/plant_sim");
    let r = wl_params::Reader::new(&p, "x");
    let m = if model == "s" {
        VehicleModel::Simplified
    } else {
        VehicleModel::Elaborated
    };
    wl_params::read_machine(&r, m).unwrap()
}

#[test]
fn scratch() {
    for m in ["s", "e"] {
        let p = plant(m);
        for (rpm, eps, pitch) in [
            (1000.0, 0.8, 0.0),
            (2200.0, 1.0, 0.0),
            (1200.0, 0.5, 0.0),
            (1500.0, 0.8, 10.0),
        ] {
            let mut x = PlantState::at_rest(&p);
            let mut u = PlantInput::new(rpm_to_rad_s(rpm), eps);
            u.pitch_rad = deg_to_rad(pitch);
            let mut o = PlantOutput::default();
            for _ in 0..30000 {
                let r = step(&p, &x, &u, 1e-3);
                x = r.0;
                o = r.1;
            }
            println!("{m} rpm {rpm} eps {eps} pitch {pitch}: v {:.3} km/h dp {:.1} bar ne {:.0} slip {:.4} relief {}", mps_to_kmh(x.speed_mps), pa_to_bar(x.dp_pa()), rad_s_to_rpm(x.engine_speed_rad_s), o.slip[0], o.relief_open);
        }
    }
}
