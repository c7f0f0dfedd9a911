//! The drive's steady state worked out from the efficiency tables and
//! the load (at a stroke, or at a speed), its two-state linearisation,
//! and the engine speed a top speed needs.

use wl_model::units::GRAVITY_M_S2;
use wl_model::PlantParams;

/// Steady state of the drive: what the efficiency tables and the load give
/// once every derivative is zero (simplified vehicle, no slip).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steady {
    /// Differential pressure.
    pub dp_pa: f64,
    /// Motor (wheel) speed.
    pub motor_rad_s: f64,
    /// Engine speed (the governor's setpoint less its droop).
    pub engine_rad_s: f64,
    /// Pump stroke.
    pub stroke: f64,
}

fn motor_eta_hm(p: &PlantParams, dp: f64, n: f64) -> f64 {
    p.motor.hydromechanical_efficiency.eval(dp.abs(), n.abs())
}

/// Load torque on one motor at `v` on `grade` (rolling resistance, grade, drag).
pub(super) fn load_torque_nm(p: &PlantParams, v_mps: f64, grade_rad: f64) -> f64 {
    let vp = &p.vehicle;
    let mg = vp.mass_kg * GRAVITY_M_S2;
    let drag = 0.5 * vp.air_density_kg_m3 * vp.drag_area_m2 * v_mps * v_mps;
    vp.wheel_radius_m * (mg * (grade_rad.sin() + vp.rolling_resistance * grade_rad.cos()) + drag)
        / 4.0
}

/// The pressure at which a motor of displacement `dm` gives `torque` at speed `n`.
pub(super) fn dp_for_torque(p: &PlantParams, dm: f64, torque: f64, n: f64) -> f64 {
    let mut dp = torque / (dm * 0.9);
    for _ in 0..100 {
        let next = torque / (dm * motor_eta_hm(p, dp, n));
        if (next - dp).abs() < 1e-3 {
            return next;
        }
        dp = next;
    }
    dp
}

/// Engine speed under the pump's torque with the governor at `cmd`.
fn engine_speed(p: &PlantParams, cmd_rad_s: f64, stroke: f64, dp: f64) -> f64 {
    let e = &p.engine;
    let pump = stroke * p.pump.displacement_m3_per_rad * dp / p.pump.hydromechanical_efficiency;
    let cmd = cmd_rad_s.clamp(e.speed_min_rad_s, e.speed_max_rad_s);
    cmd - (pump + e.friction_torque_nm) / e.governor_gain_nm_s()
}

/// Pump flow reaching the motors over the flow they need: the steady
/// flow balance of the high line is `supplied = needed`.
fn flows(p: &PlantParams, dm: f64, s: &Steady) -> (f64, f64) {
    let dp = s.dp_pa.abs();
    let supplied = p.pump.volumetric_efficiency.eval(dp, s.stroke.abs())
        * s.stroke
        * p.pump.displacement_m3_per_rad
        * s.engine_rad_s;
    let eta_vm = p.motor.volumetric_efficiency.eval(dp, s.motor_rad_s.abs());
    (supplied, 4.0 * dm * s.motor_rad_s / eta_vm)
}

/// Steady state at a fixed stroke and governor setpoint on `grade_rad`.
pub fn steady_at_stroke(
    p: &PlantParams,
    stroke: f64,
    engine_cmd_rad_s: f64,
    grade_rad: f64,
    half_displacement: bool,
) -> Steady {
    let dm = p.motor.displacement_m3_per_rad * if half_displacement { 0.5 } else { 1.0 };
    let mut s = Steady {
        dp_pa: 0.0,
        motor_rad_s: 0.0,
        engine_rad_s: engine_cmd_rad_s,
        stroke,
    };
    for _ in 0..200 {
        let v = s.motor_rad_s * p.vehicle.wheel_radius_m;
        s.dp_pa = dp_for_torque(p, dm, load_torque_nm(p, v, grade_rad), s.motor_rad_s);
        s.engine_rad_s = engine_speed(p, engine_cmd_rad_s, stroke, s.dp_pa);
        let (supplied, needed) = flows(p, dm, &s);
        let next = if needed.abs() > 0.0 {
            s.motor_rad_s * supplied / needed
        } else {
            supplied / (4.0 * dm)
        };
        if (next - s.motor_rad_s).abs() < 1e-10 {
            s.motor_rad_s = next;
            break;
        }
        s.motor_rad_s = next;
    }
    s
}

/// Steady state at `speed_mps` with the governor at `engine_cmd_rad_s`:
/// the stroke that holds it.
pub fn steady_at_speed(
    p: &PlantParams,
    speed_mps: f64,
    engine_cmd_rad_s: f64,
    grade_rad: f64,
) -> Steady {
    let dm = p.motor.displacement_m3_per_rad;
    let n = speed_mps / p.vehicle.wheel_radius_m;
    let dp = dp_for_torque(p, dm, load_torque_nm(p, speed_mps, grade_rad), n);
    let mut s = Steady {
        dp_pa: dp,
        motor_rad_s: n,
        engine_rad_s: engine_cmd_rad_s,
        stroke: 0.5,
    };
    for _ in 0..200 {
        s.engine_rad_s = engine_speed(p, engine_cmd_rad_s, s.stroke, dp);
        let (supplied, needed) = flows(p, dm, &s);
        let next = s.stroke * needed / supplied;
        if (next - s.stroke).abs() < 1e-12 {
            s.stroke = next;
            break;
        }
        s.stroke = next;
    }
    s
}

/// The two-state plant `d/dt [Δp, ω] = A [Δp, ω] + b ε` about `s` on level
/// ground (engine speed held): `(a1, a0)` of its `s² + a1 s + a0`.
pub fn two_state(p: &PlantParams, s: &Steady) -> (f64, f64) {
    let dm = p.motor.displacement_m3_per_rad;
    let r = p.vehicle.wheel_radius_m;
    let c = p.circuit.line_capacitance_m3_pa();
    let j = p.vehicle.mass_kg * r * r + 4.0 * p.vehicle.wheel_inertia_kg_m2;
    let f = |dp: f64, w: f64| {
        let (supplied, needed) = flows(
            p,
            dm,
            &Steady {
                dp_pa: dp,
                motor_rad_s: w,
                ..*s
            },
        );
        (supplied - needed) / c
    };
    let g = |dp: f64, w: f64| {
        (4.0 * motor_eta_hm(p, dp, w) * dm * dp - 4.0 * load_torque_nm(p, w * r, 0.0)) / j
    };
    let (hp, hw) = (1e3, 1e-4);
    let (dp, w) = (s.dp_pa, s.motor_rad_s);
    let f_p = (f(dp + hp, w) - f(dp - hp, w)) / (2.0 * hp);
    let f_w = (f(dp, w + hw) - f(dp, w - hw)) / (2.0 * hw);
    let g_p = (g(dp + hp, w) - g(dp - hp, w)) / (2.0 * hp);
    let g_w = (g(dp, w + hw) - g(dp, w - hw)) / (2.0 * hw);
    (-(f_p + g_w), f_p * g_w - f_w * g_p)
}

/// The engine setpoint for `speed_mps`: the lowest governed speed at which
/// the stroke needed is at most `stroke_max` (the thesis's lowest-rpm rule).
pub fn engine_for_speed(p: &PlantParams, speed_mps: f64, stroke_max: f64) -> f64 {
    let (lo, hi) = (p.engine.speed_min_rad_s, p.engine.speed_max_rad_s);
    if steady_at_speed(p, speed_mps, lo, 0.0).stroke <= stroke_max {
        return lo;
    }
    let (mut a, mut b) = (lo, hi);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if steady_at_speed(p, speed_mps, m, 0.0).stroke > stroke_max {
            a = m;
        } else {
            b = m;
        }
    }
    b
}
