//! The power-management optimiser (the thesis's open-loop "optimisation
//! unit", 2.12 and Appendix C): for a desired speed, the lowest engine speed
//! and the largest pump stroke (capped below full, so feedback has room)
//! that deliver the flow, through an inverse model with constant
//! efficiencies; the engine speed is raised when the power drawn at the
//! measured, filtered pressure needs it.

use crate::filters::FirstOrderZ;
use crate::inverse::stroke_for_flow;
use serde::{Deserialize, Serialize};
use wl_model::map::{Curve, Table2};

/// How the engine speed is chosen for a demanded flow and power.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// The thesis's heuristic: the lowest speed at which the capped stroke
    /// delivers the flow (raised for power when needed).
    LowestRpm,
    /// The speed, from that one up, with the least fuel rate: the BSFC map
    /// at the pump's torque (Table 2 for the stroke the flow takes there)
    /// plus the engine's drag.
    MinFuel,
}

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
    /// Its rise with stroke, per unit stroke, up to `stroke_max`: below the
    /// cap the inverse assumes `rise × (stroke_max − stroke)` less, as Table
    /// 2 leaks relatively more at small stroke. 0: constant in stroke (the
    /// thesis's linearised inverse). The engine speed, picked at the cap,
    /// does not see it.
    #[serde(default)]
    pub pump_efficiency_rise_per_stroke: f64,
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
    /// Engine-speed strategy.
    pub strategy: Strategy,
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
    /// Engine drag torque.
    pub engine_friction_torque_nm: f64,
    /// Brake-specific fuel consumption map (speed × torque).
    pub bsfc_g_per_kwh: Table2,
    /// Pump volumetric efficiency, Table 2 (pressure × stroke).
    pub pump_volumetric_efficiency: Table2,
    /// Pump hydro-mechanical efficiency.
    pub pump_hydromechanical_efficiency: f64,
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
            engine_friction_torque_nm: p.engine.friction_torque_nm,
            bsfc_g_per_kwh: p.engine.bsfc_g_per_kwh.clone(),
            pump_volumetric_efficiency: p.pump.volumetric_efficiency.clone(),
            pump_hydromechanical_efficiency: p.pump.hydromechanical_efficiency,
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
    /// Open-loop pump stroke (negative backwards).
    pub stroke: f64,
    /// Pump flow the inverse model asks for (negative backwards: B to A).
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

/// Fuel rate (g/s) at engine speed `w` when the pump delivers `flow`
/// against `dp` (the stroke it takes there from Table 2) without exceeding
/// the capped stroke and the torque reserve; `None` when it cannot. (The
/// lowest-rpm choice itself is always a candidate: its speed comes from the
/// optimiser's linearised efficiency, so Table 2 may put it a little above
/// the cap.)
fn fuel_rate_at(p: &OptimizerParams, m: &MachineFacts, w: f64, flow: f64, dp: f64) -> Option<f64> {
    let ideal = m.pump_displacement_m3_per_rad * w;
    let eps = stroke_for_flow(&m.pump_volumetric_efficiency, dp, flow / ideal);
    let pump_torque = eps * m.pump_displacement_m3_per_rad * dp / m.pump_hydromechanical_efficiency;
    if eps > p.stroke_max || pump_torque > p.power_reserve * m.engine_torque_curve_nm.eval(w) {
        return None;
    }
    let torque = pump_torque + m.engine_friction_torque_nm;
    Some(m.bsfc_g_per_kwh.eval(w, torque) * torque * w / 3.6e6)
}

/// The least-fuel engine speed at or above `w_lo` (25 rpm grid to the
/// governed maximum); `w_lo` itself when nothing above it burns less.
fn min_fuel_speed(p: &OptimizerParams, m: &MachineFacts, w_lo: f64, flow: f64, dp: f64) -> f64 {
    let step = 25.0 * std::f64::consts::PI / 30.0;
    let ideal = m.pump_displacement_m3_per_rad * w_lo;
    let eps = stroke_for_flow(&m.pump_volumetric_efficiency, dp, flow / ideal);
    let torque = eps * m.pump_displacement_m3_per_rad * dp / m.pump_hydromechanical_efficiency
        + m.engine_friction_torque_nm;
    let mut best = (
        w_lo,
        m.bsfc_g_per_kwh.eval(w_lo, torque) * torque * w_lo / 3.6e6,
    );
    let mut w = w_lo + step;
    while w <= m.engine_speed_max_rad_s + 1e-9 {
        if let Some(f) = fuel_rate_at(p, m, w, flow, dp) {
            if f < best.1 {
                best = (w, f);
            }
        }
        w += step;
    }
    best.0
}

/// Braking pressure over which the model inverse moves from driving to
/// braking (the pressure the charge circuit holds the low line at).
pub const BRAKING_BAND_PA: f64 = 20e5;

/// 0 while the load pressure in the direction of travel drives the machine,
/// 1 from `BRAKING_BAND_PA` of braking pressure on, linear between.
pub fn braking_weight(load_pa: f64) -> f64 {
    if load_pa.is_finite() {
        (-load_pa / BRAKING_BAND_PA).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The stroke at which the inverse's assumed pump delivers the flow that
/// needs `at_cap` with the cap's efficiency `eta_cap`: `ε η(ε) = at_cap
/// η_cap`, with `η(ε) = η_cap − rise (stroke_max − ε)` below the cap (a
/// quadratic in ε, solved in the form that does not cancel), never below
/// the 0.3 the cap's efficiency is kept above.
fn assumed_stroke(p: &OptimizerParams, at_cap: f64, eta_cap: f64) -> f64 {
    let k = p.pump_efficiency_rise_per_stroke;
    if k <= 0.0 || at_cap.is_nan() || at_cap <= 0.0 || at_cap >= p.stroke_max {
        return at_cap;
    }
    let c = at_cap * eta_cap;
    let a = eta_cap - k * p.stroke_max;
    let eps = 2.0 * c / (a + (a * a + 4.0 * k * c).sqrt());
    if a + k * eps < 0.3 {
        c / 0.3
    } else {
        eps
    }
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
    // Both directions: the optimiser works on the speed's magnitude and the
    // load pressure in the direction of travel (line B is the high line
    // backwards); the stroke takes the speed's sign.
    let v_signed = if v_mps.is_finite() { v_mps } else { 0.0 };
    let dir = if v_signed < 0.0 { -1.0 } else { 1.0 };
    let (dp_pump, dp_engine, dp_active) = if p.filters_enabled {
        (
            dir * next.dp_pump_path_pa,
            dir * next.dp_engine_path_pa,
            dir * dp >= p.engine_demand_above_pa,
        )
    } else {
        (dir * dp, dir * dp, true)
    };
    // Linearised efficiency, kept in a sane band so a wild pressure cannot divide by ~0.
    let eta_vp = (p.pump_volumetric_efficiency - p.pump_efficiency_slope_per_pa * dp_pump.max(0.0))
        .clamp(0.3, 1.0);
    let v = v_signed.abs();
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
    if p.strategy == Strategy::MinFuel && flow > 0.0 {
        w_e = min_fuel_speed(p, m, w_e, flow, dp_pump.max(0.0));
    }
    // Stroke for the engine speed the pump actually turns at: while the
    // governor is still moving toward `w_e` (2 s for 1000 rpm) the command
    // would otherwise over- or under-deliver the flow it computed.
    let w_pump = if engine_speed_rad_s.is_finite() && engine_speed_rad_s > 0.5 * lo {
        engine_speed_rad_s
    } else {
        w_e
    };
    // (Driving efficiencies also when braking: the feed-forward, from the
    // model inverse, carries what a descent changes; docs/control.md.)
    let mut stroke = assumed_stroke(p, flow / (w_pump * per_rad), eta_vp).clamp(0.0, p.stroke_max);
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
            stroke: dir * stroke,
            flow_m3_s: dir * flow,
            power_demand_w: power,
            power_limited,
            torque_limited,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use wl_model::map::Curve;

    fn facts(bsfc_low_speed: f64) -> MachineFacts {
        let rpm = std::f64::consts::PI / 30.0;
        MachineFacts {
            wheel_radius_m: 0.65,
            motor_displacement_m3_per_rad: 350e-6 / std::f64::consts::TAU,
            pump_displacement_m3_per_rad: 69e-6 / std::f64::consts::TAU,
            engine_speed_min_rad_s: 1000.0 * rpm,
            engine_speed_max_rad_s: 2200.0 * rpm,
            engine_torque_curve_nm: Curve::new(vec![0.0, 300.0], vec![450.0, 450.0]).unwrap(),
            engine_friction_torque_nm: 20.0,
            bsfc_g_per_kwh: Table2::new(
                vec![1000.0 * rpm, 2200.0 * rpm],
                vec![0.0, 500.0],
                vec![vec![bsfc_low_speed; 2], vec![220.0; 2]],
            )
            .unwrap(),
            pump_volumetric_efficiency: Table2::new(
                vec![0.0, 4e7],
                vec![0.0, 1.0],
                vec![vec![0.9, 0.9], vec![0.9, 0.9]],
            )
            .unwrap(),
            pump_hydromechanical_efficiency: 0.92,
        }
    }

    fn params() -> OptimizerParams {
        OptimizerParams {
            stroke_max: 0.8,
            pump_volumetric_efficiency: 0.9,
            pump_efficiency_slope_per_pa: 0.0,
            pump_efficiency_rise_per_stroke: 0.0,
            motor_volumetric_efficiency: 0.95,
            pump_hydromechanical_efficiency: 0.92,
            power_reserve: 0.85,
            pump_filter: FirstOrderZ {
                num: 1.0,
                pole: 0.0,
            },
            engine_filter: FirstOrderZ {
                num: 1.0,
                pole: 0.0,
            },
            engine_demand_above_pa: 2e7,
            filters_enabled: false,
            torque_limit: false,
            strategy: Strategy::MinFuel,
        }
    }

    #[test]
    fn an_efficiency_rising_with_stroke_asks_more_stroke_below_the_cap_only() {
        let flat = OptimizerParams {
            strategy: Strategy::LowestRpm,
            ..params()
        };
        let rising = OptimizerParams {
            pump_efficiency_rise_per_stroke: 0.5,
            ..flat.clone()
        };
        let (m, x) = (facts(220.0), OptimizerState::default());
        let rpm = std::f64::consts::PI / 30.0;
        // 4 km/h at 1000 rpm: below the cap.
        let (a, b) = (
            step(&flat, &m, &x, 1.1, 3e6, 1000.0 * rpm).1,
            step(&rising, &m, &x, 1.1, 3e6, 1000.0 * rpm).1,
        );
        assert_eq!(a.engine_speed_rad_s, b.engine_speed_rad_s);
        assert!(
            a.stroke < 0.8 && b.stroke > a.stroke,
            "{} vs {}",
            b.stroke,
            a.stroke
        );
        // The assumed delivery is the flow: ε η(ε) = the flat inverse's ε η.
        let eta = b.stroke * (0.9 - 0.5 * (0.8 - b.stroke));
        assert!(
            (eta - a.stroke * 0.9).abs() < 1e-12,
            "{eta} vs {}",
            a.stroke * 0.9
        );
        // 15 km/h: at the cap, the rise does not act.
        let (a, b) = (
            step(&flat, &m, &x, 4.2, 3e6, 1600.0 * rpm).1,
            step(&rising, &m, &x, 4.2, 3e6, 1600.0 * rpm).1,
        );
        assert_eq!(
            (a.stroke, a.engine_speed_rad_s),
            (b.stroke, b.engine_speed_rad_s)
        );
    }

    #[test]
    fn min_fuel_leaves_the_lowest_speed_only_when_the_map_pays_for_it() {
        let p = params();
        let x = OptimizerState::default();
        let lowest = OptimizerParams {
            strategy: Strategy::LowestRpm,
            ..p.clone()
        };
        // Flat BSFC: the drag makes every extra rpm cost fuel.
        let m = facts(220.0);
        let a = step(&lowest, &m, &x, 2.0, 5e6, 110.0).1.engine_speed_rad_s;
        let b = step(&p, &m, &x, 2.0, 5e6, 110.0).1.engine_speed_rad_s;
        assert_eq!(a, b);
        // A map that punishes low speed: min_fuel runs faster.
        let m = facts(400.0);
        let b = step(&p, &m, &x, 2.0, 5e6, 110.0).1.engine_speed_rad_s;
        assert!(b > a + 10.0, "{b} vs {a}");
    }
}
