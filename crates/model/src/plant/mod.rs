//! The plant step: engine → pump → two-line circuit → four motors → vehicle.
//!
//! Integration is semi-implicit Euler in a fixed order (engine and swash,
//! then wheels and body with the old pressure, then the pressures with the
//! new speeds). The stiff parts are solved linearly implicitly: the tire
//! contact (slip stiffness can reach thousands of 1/s near standstill), the
//! relief, charge and flushing valves (modelled as flow paths, so their
//! flow is accounted for), and the governor. docs/model.md explains why.
//!
//! The parts: `signals` (state, input and output of a step), `vehicle` (the
//! two vehicle models and the wheels' speed ratios), `losses` (the units'
//! efficiencies and torques), `circuit` (the line pressures with their
//! valves); the step itself is here.

mod circuit;
mod losses;
mod signals;
mod vehicle;

pub use signals::{MotorSetting, PlantInput, PlantOutput, PlantState, WHEEL_NAMES};
pub use vehicle::wheel_speed_ratios;

use crate::params::{PlantParams, VehicleModel, VolumetricLoss};
use crate::units::GRAVITY_M_S2;
use circuit::solve_pressures;
use losses::{efficiencies, unit_torque};
use vehicle::{FourWheels, Loads, OneWheel, Vehicle};

#[inline]
fn finite_or(v: f64, default: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        default
    }
}

/// `a.sin_cos()`, skipping the library call for an angle of exactly zero
/// (level ground, a machine that has not turned), where it is `(a, 1)`.
#[inline]
fn sin_cos(a: f64) -> (f64, f64) {
    if a == 0.0 {
        (a, 1.0)
    } else {
        a.sin_cos()
    }
}

/// Smooth sign `x/√(x² + w²)`: ±1 away from zero, linear through it over
/// `width`; returns the value and its derivative. (A square root is several
/// times cheaper than `tanh`, and this sits in the inner loop.)
#[inline]
fn smooth_sign(x: f64, width: f64) -> (f64, f64) {
    let r2 = x * x + width * width;
    let r = r2.sqrt();
    (x / r, width * width / (r2 * r))
}

/// An external resistance of `force_n` (a pile) at speed `v`: it opposes
/// the motion as a friction does, built up over the rolling resistance's
/// speed so it does not chatter at standstill. Explicit, as the air drag
/// it is added to (a pile of some tens of kN is soft beside the body's
/// mass over a millisecond step).
#[inline]
fn resistance(force_n: f64, v: f64, smoothing_mps: f64) -> f64 {
    let f = finite_or(force_n, 0.0).max(0.0);
    if f == 0.0 {
        0.0
    } else {
        f * smooth_sign(v, smoothing_mps).0
    }
}

/// Advances the plant by `dt_s`. Never fails: a non-positive or non-finite
/// `dt_s` returns the state unchanged, non-finite commands are treated as
/// "hold" (engine) and "zero stroke" (pump).
///
/// Each vehicle model has its own compiled copy of the step, with the
/// per-wheel work of the simplified model done once; the new state and the
/// output are built once, at the end, rather than cloned and patched, as
/// both are large. Prepared parameters ([`PlantParams::with_step`]) save the
/// two exponentials of the lags.
pub fn step(
    p: &PlantParams,
    x: &PlantState,
    u: &PlantInput,
    dt_s: f64,
) -> (PlantState, PlantOutput) {
    match p.model {
        VehicleModel::Simplified => step_with::<OneWheel>(p, x, u, dt_s),
        VehicleModel::Elaborated => step_with::<FourWheels>(p, x, u, dt_s),
    }
}

fn step_with<V: Vehicle>(
    p: &PlantParams,
    x: &PlantState,
    u: &PlantInput,
    dt_s: f64,
) -> (PlantState, PlantOutput) {
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        let out = PlantOutput {
            dp_pa: x.dp_pa(),
            engine_stalled: x.engine_stalled,
            ..PlantOutput::default()
        };
        return (x.clone(), out);
    }
    let dt = dt_s;
    // What depends only on the parameters, `dt` and the input comes first:
    // none of it waits for the state, so the CPU computes it (exponentials,
    // trigonometry) alongside the state-dependent chain below.
    let e = &p.engine;
    let pp = &p.pump;
    let decays = p.lag_decays(dt);
    let (governor_decay, swash_decay) = (decays.governor, decays.swash);
    let pitch = finite_or(u.pitch_rad, 0.0);
    let (sin_p, cos_p) = sin_cos(pitch);
    let (ratios, yaw_per_m) = wheel_speed_ratios(p, finite_or(u.articulation_rad, 0.0));

    let dp = x.dp_pa();
    let dp_abs = dp.abs();
    let disp_m = p.motor.displacement_m3_per_rad * u.motor_setting.fraction();
    let eff = efficiencies::<V>(p, x.stroke, dp_abs, &x.wheel_speed_rad_s);

    // ---- Engine and governor ------------------------------------------------
    let cmd = finite_or(u.engine_speed_cmd_rad_s, x.governor_ref_rad_s)
        .clamp(e.speed_min_rad_s, e.speed_max_rad_s);
    let max_change = e.rate_limit_rad_s2 * dt;
    let governor_ref =
        x.governor_ref_rad_s + (cmd - x.governor_ref_rad_s).clamp(-max_change, max_change);
    let governor_lagged = governor_ref + (x.governor_lagged_rad_s - governor_ref) * governor_decay;

    let w_e = x.engine_speed_rad_s;
    let pump_motoring = x.stroke * dp * w_e < 0.0;
    let pump_torque = unit_torque(
        x.stroke * p.pump.displacement_m3_per_rad,
        dp,
        p.pump.hydromechanical_efficiency,
        pump_motoring,
    );
    let (fric_sign, _) = smooth_sign(w_e, 1.0);
    let load = pump_torque + e.friction_torque_nm * fric_sign;
    let t_max = e.torque_curve_nm.eval(w_e);
    // With the fuel cut the engine is motored: its drag is the floor.
    let t_min = -e.motoring_torque_nm.eval(w_e);
    let k_gov = e.governor_gain_nm_s();
    let dt_j = dt / e.inertia_kg_m2;
    let (mut t_e, mut full_load) = (0.0, false);
    let w_e_new = if !x.engine_stalled {
        // Implicit in the governor term: it is the stiffest engine path.
        let implicit = 1.0 / (1.0 + dt_j * k_gov);
        let w = (w_e + dt_j * (k_gov * governor_lagged - load)) * implicit;
        t_e = k_gov * (governor_lagged - w);
        if t_e > t_max || t_e < t_min {
            full_load = t_e > t_max;
            t_e = t_e.clamp(t_min, t_max);
            w_e + dt_j * (t_e - load)
        } else {
            w
        }
    } else {
        w_e - dt_j * load
    };
    let engine_speed = w_e_new.max(0.0);
    let engine_stalled = x.engine_stalled || engine_speed < e.stall_speed_rad_s;

    // ---- Swash plate ------------------------------------------------------------
    let mut stroke_cmd = finite_or(u.stroke_cmd, 0.0).clamp(-1.0, 1.0);
    // Pressure compensator: while the pump feeds the high line, above the
    // cut-off it destrokes toward zero over the band (the swash follows with
    // its own lag and rate limit). Braking (the oil driving the pump) is not cut.
    if stroke_cmd * dp > 0.0 {
        let allowed = (1.0 - (dp_abs - pp.cutoff_pressure_pa) / pp.cutoff_band_pa).clamp(0.0, 1.0);
        stroke_cmd = stroke_cmd.clamp(-allowed, allowed);
    }
    let lagged = stroke_cmd + (x.stroke - stroke_cmd) * swash_decay;
    let max_ds = pp.swash_rate_limit_per_s * dt;
    let stroke = (x.stroke + (lagged - x.stroke).clamp(-max_ds, max_ds)).clamp(-1.0, 1.0);

    // ---- Service brake ----------------------------------------------------------
    let v = &p.vehicle;
    let sb = &v.service_brake;
    let brake_cmd = finite_or(u.service_brake_nm, 0.0).clamp(0.0, sb.torque_max_nm());
    let brake_torque = if brake_cmd == 0.0 && x.brake_torque_nm < 1e-6 {
        // Released: the lag's tail is cut, so a released brake is exactly off.
        0.0
    } else {
        brake_cmd + (x.brake_torque_nm - brake_cmd) * decays.brake
    };
    let brake_nm = sb.wheel_shares().map(|s| s * brake_torque);

    // ---- Motors and vehicle ---------------------------------------------------
    let mut motor_torque = [0.0; 4];
    for i in 0..4 {
        let motoring = dp * x.wheel_speed_rad_s[i] >= 0.0;
        motor_torque[i] = unit_torque(disp_m, dp, eff.motor_hydromechanical[i], motoring);
    }
    let mg = v.mass_kg * GRAVITY_M_S2;
    let loads = Loads {
        mg,
        cos_p,
        grade_force: mg * sin_p,
        drag: 0.5 * v.air_density_kg_m3 * v.drag_area_m2 * x.speed_mps * x.speed_mps.abs()
            + resistance(u.resistance_n, x.speed_mps, v.rolling_smoothing_speed_mps),
    };
    let veh = V::advance(v, x, u, &loads, &motor_torque, &brake_nm, &ratios, dt);
    let speed = veh.speed_mps;
    let ds = speed * dt * cos_p;
    let yaw = x.yaw_rad + yaw_per_m * speed * dt;
    let (sin_yaw, cos_yaw) = sin_cos(yaw);

    // ---- Pressures (with the new speeds) -------------------------------------------
    let c = &p.circuit;
    let a_high = x.p_a_pa >= x.p_b_pa;
    let q_pump_ideal = stroke * pp.displacement_m3_per_rad * engine_speed;
    let pump_leak = (1.0 - eff.pump_volumetric) * q_pump_ideal.abs();
    let mut q_motor_a = [0.0; 4];
    let mut motor_leak_total = 0.0;
    let distinct = V::DISTINCT_WHEELS;
    for i in 0..distinct {
        let ideal = disp_m * veh.wheel_speed_rad_s[i];
        let leak = (1.0 / eff.motor_volumetric[i] - 1.0) * ideal.abs();
        motor_leak_total += leak;
        q_motor_a[i] = ideal + if a_high { leak } else { 0.0 };
    }
    for i in distinct..4 {
        q_motor_a[i] = q_motor_a[0];
    }
    if distinct == 1 {
        motor_leak_total *= 4.0;
    }
    let lumped_leak = if c.volumetric_loss == VolumetricLoss::LumpedLeakage {
        let mean_n = veh.wheel_speed_rad_s.iter().map(|w| w.abs()).sum::<f64>() / 4.0;
        c.leakage_coefficient_m3_s_pa.eval(mean_n, dp_abs) * dp_abs
    } else {
        0.0
    };
    let q_motor_ideal: f64 = veh.wheel_speed_rad_s.iter().map(|w| disp_m * w).sum();
    // Explicit net flow into each line (leakage leaves from the high line).
    let (leak_a, leak_b) = if a_high {
        (pump_leak + motor_leak_total + lumped_leak, 0.0)
    } else {
        (0.0, pump_leak + motor_leak_total + lumped_leak)
    };
    let qa = q_pump_ideal - q_motor_ideal - leak_a;
    let qb = -q_pump_ideal + q_motor_ideal - leak_b;
    let (pa_new, pb_new, valves) = solve_pressures(c, x.p_a_pa, x.p_b_pa, qa, qb, dt);

    let dp_new = pa_new - pb_new;
    let relief_flow = valves.relief_a_to_b.abs();
    let state = PlantState {
        t_s: x.t_s + dt,
        engine_speed_rad_s: engine_speed,
        governor_ref_rad_s: governor_ref,
        governor_lagged_rad_s: governor_lagged,
        engine_stalled,
        stroke,
        p_a_pa: pa_new,
        p_b_pa: pb_new,
        distance_m: x.distance_m + speed * dt,
        x_m: x.x_m + ds * cos_yaw,
        y_m: x.y_m + ds * sin_yaw,
        yaw_rad: yaw,
        speed_mps: speed,
        accel_mps2: (speed - x.speed_mps) / dt,
        wheel_speed_rad_s: veh.wheel_speed_rad_s,
        brake_torque_nm: brake_torque,
    };
    let brake_power_w = if brake_torque > 0.0 {
        (0..4)
            .map(|i| veh.brake_torque_nm[i] * veh.wheel_speed_rad_s[i])
            .sum::<f64>()
            .max(0.0)
    } else {
        0.0
    };
    let out = PlantOutput {
        dp_pa: dp_new,
        q_pump_a_m3_s: q_pump_ideal - if a_high { pump_leak } else { 0.0 },
        q_motor_a_m3_s: q_motor_a,
        q_leak_a_m3_s: if a_high { lumped_leak } else { 0.0 },
        q_relief_a_m3_s: valves.relief_a_to_b,
        q_charge_a_m3_s: valves.charge_a,
        q_compress_a_m3_s: c.line_capacitance_m3_pa() * (pa_new - x.p_a_pa) / dt,
        relief_flow_m3_s: relief_flow,
        relief_open: relief_flow > 0.0,
        engine_torque_nm: t_e,
        pump_torque_nm: pump_torque,
        engine_torque_max_nm: t_max,
        engine_power_w: t_e * w_e,
        hydraulic_power_w: dp * (q_pump_ideal - pump_leak),
        relief_power_w: relief_flow * dp_new.abs(),
        engine_stalled,
        engine_at_full_load: full_load,
        motor_torque_nm: motor_torque,
        slip: veh.slip,
        tire_force_n: veh.tire_force_n,
        normal_force_n: veh.normal_force_n,
        wheel_ground_speed_mps: veh.wheel_ground_speed_mps,
        brake_torque_nm: veh.brake_torque_nm,
        brake_power_w,
    };
    (state, out)
}
