//! The service brake: a first-order actuator up to the axles' capacity, a
//! friction on each wheel that opposes its rotation, and its heat, which
//! closes the machine's mechanical energy balance.

use std::path::Path;
use wl_model::units::{deg_to_rad, rpm_to_rad_s};
use wl_model::{step, PlantInput, PlantOutput, PlantParams, PlantState, VehicleModel};

/// The shipped machine as `wl-params` builds it (prepared for its step).
fn shipped(model: VehicleModel) -> (PlantParams, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/iha_machine.yaml");
    let cfg = wl_params::MachineConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut p = cfg.plant.plant;
    p.model = model;
    (p, cfg.plant.step_s)
}

/// The machine rolling at `v` m/s, the pump at `stroke` (lines at charge pressure).
fn rolling(p: &PlantParams, v: f64, stroke: f64) -> PlantState {
    let r = p.vehicle.wheel_radius_m;
    PlantState {
        speed_mps: v,
        wheel_speed_rad_s: [v / r; 4],
        stroke,
        ..PlantState::at_rest(p)
    }
}

#[test]
fn the_actuator_follows_its_command_as_a_first_order_lag_up_to_the_capacity() {
    let (p, dt) = shipped(VehicleModel::Elaborated);
    let sb = &p.vehicle.service_brake;
    let tau = sb.time_constant_s;
    let n_tau = (tau / dt).round() as usize;
    let mut x = rolling(&p, 2.0, 0.3);
    let mut u = PlantInput::new(rpm_to_rad_s(1500.0), 0.3);
    u.service_brake_nm = 6000.0;
    for _ in 0..n_tau {
        x = step(&p, &x, &u, dt).0;
    }
    let frac = x.brake_torque_nm / 6000.0;
    assert!(
        (frac - (1.0 - (-1.0f64).exp())).abs() < 1e-9,
        "after one time constant: {frac} of the command"
    );
    // More than the axles hold is held at their capacity.
    u.service_brake_nm = 1e9;
    for _ in 0..20 * n_tau {
        x = step(&p, &x, &u, dt).0;
    }
    assert!((x.brake_torque_nm - sb.torque_max_nm()).abs() < 1e-6 * sb.torque_max_nm());
    // Released (0, negative or not a number): it decays and then is exactly off.
    for bad in [0.0, -500.0, f64::NAN] {
        let mut y = x.clone();
        u.service_brake_nm = bad;
        for _ in 0..200 * n_tau {
            y = step(&p, &y, &u, dt).0;
        }
        assert_eq!(y.brake_torque_nm, 0.0, "command {bad}");
    }
}

#[test]
fn a_released_brake_changes_nothing_whatever_its_capacity_and_lag() {
    for model in [VehicleModel::Simplified, VehicleModel::Elaborated] {
        let (p, dt) = shipped(model);
        let mut small = p.clone();
        small.vehicle.service_brake.front_axle_torque_max_nm = 1.0;
        small.vehicle.service_brake.rear_axle_torque_max_nm = 1.0;
        small.vehicle.service_brake.time_constant_s = 0.7;
        let (mut a, mut b) = (rolling(&p, 3.0, 0.5), rolling(&small, 3.0, 0.5));
        let mut u = PlantInput::new(rpm_to_rad_s(1600.0), 0.5);
        u.pitch_rad = deg_to_rad(-8.0);
        for k in 0..2000 {
            let (na, oa) = step(&p, &a, &u, dt);
            let (nb, ob) = step(&small, &b, &u, dt);
            assert_eq!(na, nb, "{model:?}: state at step {k}");
            assert_eq!(oa, ob, "{model:?}: output at step {k}");
            assert_eq!(oa.brake_power_w, 0.0);
            (a, b) = (na, nb);
        }
    }
}

/// The wheels' and the body's mechanical energy over one step: what the
/// motors and the grade put in, less rolling resistance, tire slip and
/// the brakes' heat, against the change of kinetic energy. Returns (the
/// step's residual, the brake heat of the step), both in J.
fn balance(
    p: &PlantParams,
    x: &PlantState,
    u: &PlantInput,
    n: &PlantState,
    o: &PlantOutput,
    dt: f64,
) -> (f64, f64) {
    let v = &p.vehicle;
    let r = v.wheel_radius_m;
    let g = 9.80665;
    let ke = |s: &PlantState| {
        0.5 * v.mass_kg * s.speed_mps * s.speed_mps
            + s.wheel_speed_rad_s
                .iter()
                .map(|w| 0.5 * v.wheel_inertia_kg_m2 * w * w)
                .sum::<f64>()
    };
    let smooth = |s: f64| s / (s * s + v.rolling_smoothing_speed_mps.powi(2)).sqrt();
    let motors: f64 = (0..4)
        .map(|i| o.motor_torque_nm[i] * n.wheel_speed_rad_s[i])
        .sum();
    let grade = -v.mass_kg * g * u.pitch_rad.sin() * n.speed_mps;
    let (roll, slip) = match p.model {
        VehicleModel::Simplified => (
            v.rolling_resistance
                * v.mass_kg
                * g
                * u.pitch_rad.cos()
                * smooth(x.speed_mps)
                * n.speed_mps,
            0.0,
        ),
        VehicleModel::Elaborated => (
            (0..4)
                .map(|i| {
                    r * v.rolling_resistance
                        * o.normal_force_n[i]
                        * smooth(x.wheel_speed_rad_s[i] * r)
                        * n.wheel_speed_rad_s[i]
                })
                .sum(),
            (0..4)
                .map(|i| {
                    o.tire_force_n[i] * (r * n.wheel_speed_rad_s[i] - o.wheel_ground_speed_mps[i])
                })
                .sum(),
        ),
    };
    let brake = o.brake_power_w * dt;
    let residual = ke(n) - ke(x) - (motors + grade - roll - slip) * dt + brake;
    (residual, brake)
}

#[test]
fn the_brake_heat_closes_the_mechanical_energy_balance_on_a_descent() {
    for model in [VehicleModel::Simplified, VehicleModel::Elaborated] {
        let (p, dt) = shipped(model);
        let mut x = rolling(&p, 3.0, 0.4);
        let mut u = PlantInput::new(rpm_to_rad_s(1500.0), 0.4);
        u.pitch_rad = deg_to_rad(-15.0);
        u.service_brake_nm = 5000.0;
        let (mut residual, mut heat, mut ke_change) = (0.0, 0.0, 0.0);
        for _ in 0..(5.0 / dt) as usize {
            let (n, o) = step(&p, &x, &u, dt);
            assert!(
                o.brake_power_w >= 0.0,
                "{model:?}: the brakes only take heat in"
            );
            let (r, h) = balance(&p, &x, &u, &n, &o, dt);
            residual += r;
            heat += h;
            ke_change += 0.5 * p.vehicle.mass_kg * (n.speed_mps.powi(2) - x.speed_mps.powi(2));
            x = n;
        }
        eprintln!(
            "{model:?}: brake heat {:.1} kJ, residual {:.3} kJ, kinetic energy change {:.1} kJ, end speed {:.2} m/s",
            heat / 1e3,
            residual / 1e3,
            ke_change / 1e3,
            x.speed_mps
        );
        assert!(
            heat > 50e3,
            "{model:?}: the brakes took only {heat} J: the test proves nothing"
        );
        assert!(
            residual.abs() < 1e-3 * heat,
            "{model:?}: {residual} J unaccounted for against {heat} J of brake heat"
        );
    }
}

#[test]
fn the_brake_torque_opposes_each_wheel_s_rotation_in_either_direction() {
    let (p, dt) = shipped(VehicleModel::Elaborated);
    for v in [2.0, -2.0] {
        let mut x = rolling(&p, v, 0.0);
        x.brake_torque_nm = 4000.0;
        let mut u = PlantInput::new(rpm_to_rad_s(1000.0), 0.0);
        u.service_brake_nm = 4000.0;
        let (_, o) = step(&p, &x, &u, dt);
        for (i, t) in o.brake_torque_nm.iter().enumerate() {
            assert!(t * v > 0.0, "speed {v}: wheel {i} brake torque {t}");
            assert!((t.abs() - 1000.0).abs() < 10.0, "a quarter each: {t}");
        }
        assert!(o.brake_power_w > 0.0);
    }
}
