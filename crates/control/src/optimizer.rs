//! The power-management optimiser (the thesis's open-loop "optimisation
//! unit", 2.12 and Appendix C): for a desired speed, the lowest engine speed
//! and the largest pump stroke (capped below full, so feedback has room)
//! that deliver the flow, through an inverse model with constant
//! efficiencies; the engine speed is raised when the power drawn at the
//! measured, filtered pressure needs it.

use crate::filters::FirstOrderZ;
use serde::{Deserialize, Serialize};
use wl_model::map::Curve;

/// Optimiser settings (SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizerParams {
    /// Largest open-loop stroke (thesis: 0.8, leaving 0.2 to feedback).
    pub stroke_max: f64,
    /// Pump volumetric efficiency the inverse model assumes at zero pressure.
    pub pump_volumetric_efficiency: f64,
    /// Its linearised fall with pressure, per pascal (thesis: the
    /// efficiency block fed by the G1-filtered pressure).
    pub pump_efficiency_slope_per_pa: f64,
    /// Motor volumetric efficiency the inverse model assumes (constant).
    pub motor_volumetric_efficiency: f64,
    /// Pump hydro-mechanical efficiency the power estimate assumes.
    pub pump_hydromechanical_efficiency: f64,
    /// Fraction of the full-load power the optimiser lets the pump draw.
    pub power_reserve: f64,
    /// Appendix C G1 on the pump-angle/efficiency path.
    pub pump_filter: FirstOrderZ,
    /// Appendix C G2 on the engine-demand path.
    pub engine_filter: FirstOrderZ,
    /// Pressure above which the engine-demand path acts (thesis: 200 bar).
    pub engine_demand_above_pa: f64,
    /// Use the filters (the thesis's fix); `false` feeds raw pressure to both paths.
    pub filters_enabled: bool,
    /// The "minimizer" of Appendix C: cap the stroke so the pump torque at
    /// the (pump-path) pressure stays within the reserve of the full-load
    /// torque at the measured engine speed. It protects the engine from
    /// stalling, and it closes the pressure loop that oscillates unfiltered.
    pub torque_limit: bool,
}

/// Machine facts the inverse model needs (from `machine.*`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MachineFacts {
    /// Tire rolling radius.
    pub wheel_radius_m: f64,
    /// Full displacement of one motor.
    pub motor_displacement_m3_per_rad: f64,
    /// Full pump displacement.
    pub pump_displacement_m3_per_rad: f64,
    /// Governed engine range.
    pub engine_speed_min_rad_s: f64,
    /// Governed engine range.
    pub engine_speed_max_rad_s: f64,
    /// Full-load torque curve.
    pub engine_torque_curve_nm: Curve,
}

impl MachineFacts {
    /// Takes the facts from the plant parameters (one source of truth).
    pub fn from_plant(p: &wl_model::PlantParams) -> Self {
        Self {
            wheel_radius_m: p.vehicle.wheel_radius_m,
            motor_displacement_m3_per_rad: p.motor.displacement_m3_per_rad,
            pump_displacement_m3_per_rad: p.pump.displacement_m3_per_rad,
            engine_speed_min_rad_s: p.engine.speed_min_rad_s,
            engine_speed_max_rad_s: p.engine.speed_max_rad_s,
            engine_torque_curve_nm: p.engine.torque_curve_nm.clone(),
        }
    }
}

/// Filter states.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OptimizerState {
    /// G1 output.
    pub dp_pump_path_pa: f64,
    /// G2 output.
    pub dp_engine_path_pa: f64,
}

impl OptimizerState {
    /// Filters settled at the measured pressure (bumpless start).
    pub fn settled(p: &OptimizerParams, dp_pa: f64) -> Self {
        Self {
            dp_pump_path_pa: p.pump_filter.steady(dp_pa),
            dp_engine_path_pa: p.engine_filter.steady(dp_pa),
        }
    }
}

/// What the optimiser commands.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct OptimizerOutput {
    /// Engine governor setpoint.
    pub engine_speed_rad_s: f64,
    /// Open-loop pump stroke.
    pub stroke: f64,
    /// Pump flow the inverse model asks for.
    pub flow_m3_s: f64,
    /// Power the pump is estimated to draw at that flow.
    pub power_demand_w: f64,
    /// The engine speed was raised for power, not flow.
    pub power_limited: bool,
    /// The stroke was capped by the engine's torque (the minimizer bound).
    pub torque_limited: bool,
}

/// Full-load power at `w` (rad/s).
fn max_power_w(m: &MachineFacts, w: f64) -> f64 {
    m.engine_torque_curve_nm.eval(w) * w
}

/// One optimiser tick for the desired speed `v_mps`, the measured `dp_pa`
/// and the measured engine speed.
pub fn step(
    p: &OptimizerParams,
    m: &MachineFacts,
    x: &OptimizerState,
    v_mps: f64,
    dp_pa: f64,
    engine_speed_rad_s: f64,
) -> (OptimizerState, OptimizerOutput) {
    let dp = if dp_pa.is_finite() {
        dp_pa
    } else {
        x.dp_engine_path_pa
    };
    let next = OptimizerState {
        dp_pump_path_pa: p.pump_filter.step(x.dp_pump_path_pa, dp),
        dp_engine_path_pa: p.engine_filter.step(x.dp_engine_path_pa, dp),
    };
    let (dp_pump, dp_engine, dp_active) = if p.filters_enabled {
        (
            next.dp_pump_path_pa,
            next.dp_engine_path_pa,
            dp >= p.engine_demand_above_pa,
        )
    } else {
        (dp, dp, true)
    };
    // Linearised efficiency, kept in a sane band so a wild pressure cannot divide by ~0.
    let eta_vp = (p.pump_volumetric_efficiency - p.pump_efficiency_slope_per_pa * dp_pump.max(0.0))
        .clamp(0.3, 1.0);
    let v = if v_mps.is_finite() {
        v_mps.max(0.0)
    } else {
        0.0
    };
    let w_wheel = v / m.wheel_radius_m;
    let flow = 4.0 * m.motor_displacement_m3_per_rad * w_wheel / p.motor_volumetric_efficiency;
    let per_rad = m.pump_displacement_m3_per_rad * eta_vp;
    // Lowest engine speed at which the capped stroke delivers the flow.
    let (lo, hi) = (m.engine_speed_min_rad_s, m.engine_speed_max_rad_s);
    let mut w_e = (flow / (p.stroke_max * per_rad)).clamp(lo, hi);
    // Power the pump draws: Δp·Q/η_hm (the stroke cancels out of T·ω).
    let power = dp_engine.max(0.0) * flow / (eta_vp * p.pump_hydromechanical_efficiency);
    let mut power_limited = false;
    if dp_active && power > p.power_reserve * max_power_w(m, w_e) {
        // Lowest speed whose reserve covers the demand: bisection on the
        // rising part of the power curve, 30 halvings ≈ 1e-7 of the range.
        let (mut a, mut b) = (w_e, hi);
        if p.power_reserve * max_power_w(m, b) <= power {
            w_e = b;
        } else {
            for _ in 0..30 {
                let mid = 0.5 * (a + b);
                if p.power_reserve * max_power_w(m, mid) >= power {
                    b = mid;
                } else {
                    a = mid;
                }
            }
            w_e = b;
        }
        power_limited = true;
    }
    // Stroke for the engine speed the pump actually turns at: while the
    // governor is still moving toward `w_e` (2 s for 1000 rpm) the command
    // would otherwise over- or under-deliver the flow it computed.
    let w_pump = if engine_speed_rad_s.is_finite() && engine_speed_rad_s > 0.5 * lo {
        engine_speed_rad_s
    } else {
        w_e
    };
    let mut stroke = (flow / (w_pump * per_rad)).clamp(0.0, p.stroke_max);
    let mut torque_limited = false;
    if p.torque_limit && dp_pump > 0.0 && engine_speed_rad_s.is_finite() {
        let t_avail = p.power_reserve * m.engine_torque_curve_nm.eval(engine_speed_rad_s);
        let cap = t_avail * p.pump_hydromechanical_efficiency
            / (m.pump_displacement_m3_per_rad * dp_pump);
        if cap < stroke {
            stroke = cap.max(0.0);
            torque_limited = true;
        }
    }
    (
        next,
        OptimizerOutput {
            engine_speed_rad_s: w_e,
            stroke,
            flow_m3_s: flow,
            power_demand_w: power,
            power_limited,
            torque_limited,
        },
    )
}
