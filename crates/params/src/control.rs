//! The power_optimizer and cruise_controller nodes' keys → wl-control parameters.

use crate::error::{ParamError, ParamErrorKind};
use crate::reader::{Range, Reader};
use wl_control::filters::FirstOrderZ;
use wl_control::stability::{self, RegionPlant, MIN_GAIN_MARGIN_DB};
use wl_control::{
    AntiWindup, BrakeParams, CruiseParams, FeedForward, GuardParams, OptimizerParams, PidForm,
    PidGains, PreviewParams, Region, SpeedErrorUnit, Strategy,
};
use wl_model::units::{bar_to_pa, deg_to_rad, kmh_to_mps, rpm_to_rad_s};
use wl_model::{PlantParams, VehicleModel};

/// Optimiser settings with its period.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizerConfig {
    /// Parameters.
    pub params: OptimizerParams,
    /// Tick period.
    pub period_s: f64,
}

/// Cruise-controller settings with its period.
#[derive(Debug, Clone, PartialEq)]
pub struct CruiseConfig {
    /// Parameters.
    pub params: CruiseParams,
    /// Tick period.
    pub period_s: f64,
}

/// Names of the gain regions, in band order (Table 4).
pub const REGION_NAMES: [&str; 3] = ["low", "intermediate", "high"];

/// Re-discretises `num/(z − pole)` given at `from_s` for step `to_s`,
/// through the first-order lag it samples (same DC gain and time constant).
fn resample(
    r: &Reader,
    key: &str,
    num: f64,
    pole: f64,
    from_s: f64,
    to_s: f64,
) -> Result<FirstOrderZ, ParamError> {
    if !(pole > 0.0 && pole < 1.0) {
        return Err(r.error(
            key,
            ParamErrorKind::Invalid(format!("= {pole}: pole must be in (0, 1) for a low-pass")),
        ));
    }
    let gain = num / (1.0 - pole);
    let tau = -from_s / pole.ln();
    let new_pole = (-to_s / tau).exp();
    Ok(FirstOrderZ {
        num: gain * (1.0 - new_pole),
        pole: new_pole,
    })
}

/// Reads the power_optimizer node's keys.
pub fn read_optimizer(r: &Reader, plant: &PlantParams) -> Result<OptimizerConfig, ParamError> {
    let period_s = r.f64("period_s", Range::closed(1e-4, 1.0))?;
    let ts = r.f64("filters.sample_time_s", Range::closed(1e-5, 1.0))?;
    let pump_num = r.f64("filters.pump_num", Range::positive(1.0))?;
    let pump_pole = r.f64("filters.pump_pole", Range::closed(0.0, 1.0))?;
    let engine_num = r.f64("filters.engine_num", Range::positive(1.0))?;
    let engine_pole = r.f64("filters.engine_pole", Range::closed(0.0, 1.0))?;
    let params = OptimizerParams {
        stroke_max: r.f64("stroke_max", Range::above(0.0, 1.0))?,
        pump_volumetric_efficiency: r.f64("pump_volumetric_efficiency", Range::above(0.0, 1.0))?,
        pump_efficiency_slope_per_pa: r
            .f64("pump_efficiency_drop_per_100bar", Range::closed(0.0, 0.5))?
            / bar_to_pa(100.0),
        pump_efficiency_rise_per_stroke: r
            .f64("pump_efficiency_rise_per_stroke", Range::closed(0.0, 1.0))?,
        motor_volumetric_efficiency: r
            .f64("motor_volumetric_efficiency", Range::above(0.0, 1.0))?,
        pump_hydromechanical_efficiency: r
            .f64("pump_hydromechanical_efficiency", Range::above(0.0, 1.0))?,
        power_reserve: r.f64("power_reserve", Range::above(0.0, 1.0))?,
        pump_filter: resample(r, "filters.pump_pole", pump_num, pump_pole, ts, period_s)?,
        engine_filter: resample(
            r,
            "filters.engine_pole",
            engine_num,
            engine_pole,
            ts,
            period_s,
        )?,
        engine_demand_above_pa: bar_to_pa(r.f64(
            "filters.engine_active_above_bar",
            Range::closed(0.0, 1000.0),
        )?),
        filters_enabled: r.bool("filters.enabled")?,
        torque_limit: r.bool("torque_limit")?,
        strategy: r.choice(
            "strategy",
            &[
                ("lowest_rpm", Strategy::LowestRpm),
                ("min_fuel", Strategy::MinFuel),
            ],
        )?,
    };
    if params.power_reserve * plant.engine.torque_curve_nm.max_y() <= 0.0 {
        return Err(r.error(
            "power_reserve",
            ParamErrorKind::Invalid("leaves no engine power".into()),
        ));
    }
    Ok(OptimizerConfig { params, period_s })
}

/// Reads the cruise_controller node's keys.
pub fn read_cruise(r: &Reader, plant: &PlantParams) -> Result<CruiseConfig, ParamError> {
    let period_s = r.f64("period_s", Range::closed(1e-4, 1.0))?;
    let mut regions = Vec::new();
    for name in REGION_NAMES {
        let k = |f: &str| format!("regions.{name}.{f}");
        let lo = r.f64(&k("motor_speed_min_rpm"), Range::closed(0.0, 1000.0))?;
        let hi = r.f64(&k("motor_speed_max_rpm"), Range::above(0.0, 1000.0))?;
        if hi <= lo {
            return Err(r.error(
                &k("motor_speed_max_rpm"),
                ParamErrorKind::Invalid("must be above motor_speed_min_rpm".into()),
            ));
        }
        let gains = PidGains {
            kp: r.f64(&k("kp_per_mps"), Range::closed(0.0, 100.0))?,
            ti: r.f64(&k("ti_s"), Range::above(0.0, 1.0e4))?,
            td: r.f64(&k("td_s"), Range::closed(0.0, 100.0))?,
            tf_s: r.f64(&k("tf_s"), Range::above(0.0, 100.0))?,
        };
        let ff = r.f64(&k("ff_stroke_per_deg"), Range::closed(-1.0, 1.0))?;
        regions.push(Region {
            lo_rad_s: rpm_to_rad_s(lo),
            hi_rad_s: rpm_to_rad_s(hi),
            gains,
            ff_per_rad: ff / deg_to_rad(1.0),
        });
    }
    for (i, w) in regions.windows(2).enumerate() {
        if (w[0].hi_rad_s - w[1].lo_rad_s).abs() > 1e-9 {
            let key = format!("regions.{}.motor_speed_min_rpm", REGION_NAMES[i + 1]);
            return Err(r.error(
                &key,
                ParamErrorKind::Invalid(format!(
                    "bands must be contiguous and must not overlap: must equal regions.{}.motor_speed_max_rpm",
                    REGION_NAMES[i]
                )),
            ));
        }
    }
    if regions.first().is_some_and(|g| g.lo_rad_s != 0.0) {
        return Err(r.error(
            "regions.low.motor_speed_min_rpm",
            ParamErrorKind::Invalid("the lowest band must start at 0".into()),
        ));
    }
    let stroke_min = r.f64("stroke_min", Range::closed(-1.0, 1.0))?;
    let stroke_max = r.f64("stroke_max", Range::closed(-1.0, 1.0))?;
    if stroke_max <= stroke_min {
        return Err(r.error(
            "stroke_max",
            ParamErrorKind::Invalid("must be above stroke_min".into()),
        ));
    }
    let params = CruiseParams {
        regions,
        pid_form: r.choice(
            "pid_form",
            &[
                ("parallel", PidForm::Parallel),
                ("standard", PidForm::Standard),
            ],
        )?,
        error_unit: r.choice(
            "error_unit",
            &[("kmh", SpeedErrorUnit::Kmh), ("mps", SpeedErrorUnit::Mps)],
        )?,
        region_hysteresis_rad_s: rpm_to_rad_s(
            r.f64("region_hysteresis_rpm", Range::closed(0.0, 20.0))?,
        ),
        feedback_authority: r.f64("feedback_authority", Range::closed(0.0, 1.0))?,
        stroke_min,
        stroke_max,
        anti_windup: r.choice(
            "anti_windup",
            &[
                ("back_calculation", AntiWindup::BackCalculation),
                ("conditional", AntiWindup::Conditional),
                ("none", AntiWindup::None),
            ],
        )?,
        tracking_time_s: r.f64("tracking_time_s", Range::above(0.0, 1000.0))?,
        reference_time_constant_s: r.f64("reference_time_constant_s", Range::closed(0.0, 100.0))?,
        reference_max_accel_mps2: r.f64("reference_max_accel_mps2", Range::positive(20.0))?,
        reference_max_jerk_mps3: r.f64("reference_max_jerk_mps3", Range::positive(1000.0))?,
        feed_forward: r.choice(
            "feed_forward",
            &[
                ("model_inverse", FeedForward::ModelInverse),
                ("region_constants", FeedForward::RegionConstants),
            ],
        )?,
        wheel_radius_m: plant.vehicle.wheel_radius_m,
        preview: PreviewParams {
            horizon_s: r.f64("predictive.horizon_s", Range::closed(0.0, 30.0))?,
            sample_s: r.f64("predictive.sample_s", Range::above(0.0, 10.0))?,
            stroke_lead_s: r.f64("predictive.stroke_lead_s", Range::closed(0.0, 10.0))?,
            engine_margin_s: r.f64("predictive.engine_margin_s", Range::closed(0.0, 10.0))?,
            nominal_friction: r.f64("predictive.nominal_friction", Range::above(0.0, 2.0))?,
        },
        guard: read_guard(r, plant)?,
        service_brake: read_service_brake(r, plant)?,
    };
    check_guard_against_strokes(r, plant, &params)?;
    check_gain_stability(r, plant, &params, period_s)?;
    Ok(CruiseConfig { params, period_s })
}

/// The model names under `gain_check.`, as `plant_sim`'s `model` spells them.
const MODEL_NAMES: [(&str, VehicleModel); 2] = [
    ("elaborated", VehicleModel::Elaborated),
    ("simplified", VehicleModel::Simplified),
];

/// Reads `gain_check.*`: each model's region plants (derived, shipped in
/// the file; `wl_analysis::gain_check`), and returns those of the model
/// the plant runs.
fn read_gain_check(
    r: &Reader,
    plant: &PlantParams,
    period_s: f64,
) -> Result<Vec<RegionPlant>, ParamError> {
    let at = r.f64("gain_check.period_s", Range::positive(1.0))?;
    if (at - period_s).abs() > 1e-12 {
        return Err(r.error(
            "gain_check.period_s",
            ParamErrorKind::Invalid(format!(
                "rule gain-stability: the check's plants are sampled at {at} s but the controller runs at period_s {period_s} s (derive them again: scripts/reference-docs.sh)"
            )),
        ));
    }
    let mut chosen = Vec::new();
    for (model, kind) in MODEL_NAMES {
        for name in REGION_NAMES {
            let key = |f: &str| format!("gain_check.{model}.{name}.{f}");
            let num = r.f64_array(&key("num"), None, Range::closed(-1e6, 1e6))?;
            let den = r.f64_array(&key("den"), None, Range::closed(-1e6, 1e6))?;
            if den.first().is_none_or(|&d| d == 0.0) || num.len() >= den.len() {
                return Err(r.error(
                    &key("den"),
                    ParamErrorKind::Invalid(
                        "needs a nonzero leading coefficient and more coefficients than num (a strictly proper plant)".into(),
                    ),
                ));
            }
            if !stability::schur_stable(&den) {
                return Err(r.error(
                    &key("den"),
                    ParamErrorKind::Invalid(
                        "the drive's linear plant must itself be stable (its poles inside the unit circle)".into(),
                    ),
                ));
            }
            if kind == plant.model {
                chosen.push(RegionPlant { num, den });
            }
        }
    }
    Ok(chosen)
}

/// Rule `gain-stability`: each region's gains must leave the discrete
/// closed loop on that region's linearised plant stable with at least
/// [`MIN_GAIN_MARGIN_DB`] of gain margin (`wl_control::stability`).
fn check_gain_stability(
    r: &Reader,
    plant: &PlantParams,
    c: &CruiseParams,
    period_s: f64,
) -> Result<(), ParamError> {
    let plants = read_gain_check(r, plant, period_s)?;
    let model = MODEL_NAMES
        .iter()
        .find(|(_, k)| *k == plant.model)
        .map_or("configured", |(n, _)| n);
    for (i, (name, g)) in REGION_NAMES.iter().zip(&plants).enumerate() {
        let gains = c.gains(i);
        let Err(margin) = stability::check(g, &gains, period_s, MIN_GAIN_MARGIN_DB) else {
            continue;
        };
        let found = margin.map_or("is unstable".to_string(), |m| {
            format!("has {m:.2} dB of gain margin, less than the {MIN_GAIN_MARGIN_DB} dB needed")
        });
        return Err(r.error(
            &format!("regions.{name}.kp_per_mps"),
            ParamErrorKind::Invalid(format!(
                "rule gain-stability: with region {name}'s gains (kp_per_mps, ti_s, td_s, tf_s as pid_form and error_unit read them) the closed loop on the {model} model's linearised plant {found}"
            )),
        ));
    }
    Ok(())
}

/// The largest |safe stroke|: the stroke the controller ramps to while
/// blind must leave the machine at standstill or braking. At 0.05 the
/// pump's flow at idle moves the machine at most about 0.6 km/h, within
/// the zero tolerance of a swash plate (docs/safety.md).
pub const SAFE_STROKE_MAX_ABS: f64 = 0.05;

/// The speed the machine makes at full stroke and the governed maximum
/// engine speed without any loss (the pump's flow shared by the four wheel
/// motors): no setpoint can be reached beyond it, either way.
pub fn ideal_top_speed_mps(p: &PlantParams) -> f64 {
    p.pump.displacement_m3_per_rad * p.engine.speed_max_rad_s
        / (4.0 * p.motor.displacement_m3_per_rad)
        * p.vehicle.wheel_radius_m
}

/// Rules across the guard and the stroke limits, each refusal naming its
/// rule: a safe stroke that is standstill-or-braking and inside the stroke
/// limits, and setpoint limits the stroke limits can reach (a reverse
/// setpoint needs a reverse stroke; no setpoint beyond the top speed the
/// stroke allows). Reverse drive is legitimate: negative strokes and
/// setpoints pass when they are consistent.
fn check_guard_against_strokes(
    r: &Reader,
    plant: &PlantParams,
    c: &CruiseParams,
) -> Result<(), ParamError> {
    let g = &c.guard;
    let invalid = |key: &str, why: String| Err(r.error(key, ParamErrorKind::Invalid(why)));
    if g.safe_stroke.abs() > SAFE_STROKE_MAX_ABS {
        return invalid(
            "guard.safe_stroke",
            format!(
                "rule safe-stroke-standstill: |safe_stroke| must be at most {SAFE_STROKE_MAX_ABS} (the stroke held while blind must stop or brake the machine, not drive it)"
            ),
        );
    }
    if !(c.stroke_min..=c.stroke_max).contains(&g.safe_stroke) {
        return invalid(
            "guard.safe_stroke",
            "rule safe-stroke-within-limits: must lie in [stroke_min, stroke_max]".into(),
        );
    }
    let v_top = ideal_top_speed_mps(plant);
    let kmh = |v: f64| v * 3.6;
    if g.setpoint_max_mps > c.stroke_max.max(0.0) * v_top + 1e-9 {
        return invalid(
            "guard.setpoint_max_kmh",
            format!(
                "rule setpoint-reachable: must be at most stroke_max × the top speed ({:.1} km/h at stroke {}, full stroke {:.1} km/h lossless)",
                kmh(c.stroke_max.max(0.0) * v_top),
                c.stroke_max,
                kmh(v_top)
            ),
        );
    }
    if g.setpoint_min_mps < c.stroke_min.min(0.0) * v_top - 1e-9 {
        return invalid(
            "guard.setpoint_min_kmh",
            format!(
                "rule setpoint-reachable: must be at least stroke_min × the top speed ({:.1} km/h at stroke_min {}; a reverse setpoint needs a reverse stroke)",
                kmh(c.stroke_min.min(0.0) * v_top),
                c.stroke_min
            ),
        );
    }
    Ok(())
}

/// Reads `service_brake.*`: when and how hard the controller applies the
/// service brake; its capacity is the machine's
/// (`machine.vehicle.service_brake`). The engine threshold must lie above
/// the governed range, or the brake would act in level driving.
pub fn read_service_brake(r: &Reader, plant: &PlantParams) -> Result<BrakeParams, ParamError> {
    let k = |f: &str| format!("service_brake.{f}");
    let on_key = k("engine_speed_on_rpm");
    let on = rpm_to_rad_s(r.f64(&on_key, Range::positive(20_000.0))?);
    if on <= plant.engine.speed_max_rad_s {
        return Err(r.error(
            &on_key,
            ParamErrorKind::Invalid(
                "must be above machine.engine.speed_max_rpm (the governed range ends there; below it the engine is not being driven by the pump)".into(),
            ),
        ));
    }
    let per_rpm = 1.0 / rpm_to_rad_s(1.0);
    let per_bar = 1.0 / bar_to_pa(1.0);
    let gain = Range::closed(0.0, 1.0e6);
    Ok(BrakeParams {
        engine_speed_on_rad_s: on,
        engine_kp_nm_s_per_rad: r.f64(&k("engine_kp_nm_per_rpm"), gain)? * per_rpm,
        engine_ki_nm_per_rad: r.f64(&k("engine_ki_nm_per_rpm_s"), gain)? * per_rpm,
        pressure_on_pa: bar_to_pa(r.f64(&k("pressure_on_bar"), Range::positive(10_000.0))?),
        pressure_kp_nm_per_pa: r.f64(&k("pressure_kp_nm_per_bar"), gain)? * per_bar,
        pressure_ki_nm_per_pa_s: r.f64(&k("pressure_ki_nm_per_bar_s"), gain)? * per_bar,
        torque_max_nm: plant.vehicle.service_brake.torque_max_nm(),
    })
}

/// Reads `guard.*` of the cruise_controller (docs/safety.md); the engine's
/// rate limit and the relief pressure come from the machine.
pub fn read_guard(r: &Reader, plant: &PlantParams) -> Result<GuardParams, ParamError> {
    let k = |f: &str| format!("guard.{f}");
    let sp_min = r.f64(&k("setpoint_min_kmh"), Range::closed(-50.0, 50.0))?;
    let sp_max = r.f64(&k("setpoint_max_kmh"), Range::closed(-50.0, 50.0))?;
    if sp_max <= sp_min {
        return Err(r.error(
            &k("setpoint_max_kmh"),
            ParamErrorKind::Invalid("must be above guard.setpoint_min_kmh".into()),
        ));
    }
    let start = r.f64(&k("overspeed_start_rpm"), Range::positive(10_000.0))?;
    let hold = r.f64(&k("overspeed_hold_rpm"), Range::positive(10_000.0))?;
    if hold <= start {
        return Err(r.error(
            &k("overspeed_hold_rpm"),
            ParamErrorKind::Invalid("must be above guard.overspeed_start_rpm".into()),
        ));
    }
    Ok(GuardParams {
        setpoint_min_mps: kmh_to_mps(sp_min),
        setpoint_max_mps: kmh_to_mps(sp_max),
        deadman_timeout_s: r.f64(&k("deadman_timeout_s"), Range::positive(60.0))?,
        imu_timeout_s: r.f64(&k("imu_timeout_s"), Range::positive(60.0))?,
        ff_fade_time_s: r.f64(&k("ff_fade_time_s"), Range::closed(0.0, 60.0))?,
        state_timeout_s: r.f64(&k("state_timeout_s"), Range::positive(60.0))?,
        safe_stroke: r.f64(&k("safe_stroke"), Range::closed(-1.0, 1.0))?,
        safe_stroke_rate_per_s: r.f64(&k("safe_stroke_rate_per_s"), Range::positive(100.0))?,
        safe_stroke_ease_s: r.f64(&k("safe_stroke_ease_s"), Range::closed(0.0, 60.0))?,
        droop_fraction: r.f64(&k("droop_fraction"), Range::above(0.0, 1.0))?,
        droop_backoff_per_s: r.f64(&k("droop_backoff_per_s"), Range::positive(100.0))?,
        engine_rate_limit_rad_s2: plant.engine.rate_limit_rad_s2,
        engine_lag_s: plant.engine.governor_lag_s,
        relief_pressure_pa: plant.circuit.relief_pressure_pa,
        relief_margin_pa: bar_to_pa(r.f64(&k("relief_margin_bar"), Range::closed(0.0, 100.0))?),
        relief_warn_s: r.f64(&k("relief_warn_s"), Range::positive(3600.0))?,
        overspeed_start_rad_s: rpm_to_rad_s(start),
        overspeed_hold_rad_s: rpm_to_rad_s(hold),
    })
}
