//! `machine.*` (the physical machine, shared by all nodes) and the
//! plant_sim node's own keys → [`wl_model::PlantParams`].

use crate::error::{ParamError, ParamErrorKind};
use crate::reader::{Range, Reader};
use wl_model::map::{BandMap, Curve, Table2};
use wl_model::units::{bar_to_pa, cc_per_rev_to_m3_per_rad, deg_to_rad, lpm_to_m3_s, rpm_to_rad_s};
use wl_model::{
    CircuitParams, EngineParams, MapSource, MotorParams, PlantParams, PumpParams,
    ServiceBrakeParams, TireParams, VehicleModel, VehicleParams, VolumetricLoss,
};

const EFFICIENCY: Range = Range::above(0.0, 1.0);
const PRESSURE_AXIS_BAR: Range = Range::closed(-10.0, 1.0e5);
const SPEED_AXIS_RPM: Range = Range::closed(-10.0, 10_000.0);

fn table(
    r: &Reader,
    key: &str,
    row_axis: &str,
    col_axis: &str,
    row_scale: f64,
    col_scale: f64,
) -> Result<Table2, ParamError> {
    let rows = r.f64_array(&format!("{key}.{row_axis}"), None, PRESSURE_AXIS_BAR)?;
    let cols = r.f64_array(&format!("{key}.{col_axis}"), None, SPEED_AXIS_RPM)?;
    let vals_key = format!("{key}.values");
    let vals = r.f64_array(&vals_key, Some(rows.len() * cols.len()), EFFICIENCY)?;
    let grid: Vec<Vec<f64>> = vals
        .chunks(cols.len().max(1))
        .map(<[f64]>::to_vec)
        .collect();
    Table2::new(
        rows.iter().map(|v| v * row_scale).collect(),
        cols.iter().map(|v| v * col_scale).collect(),
        grid,
    )
    .map_err(|e| r.error(&vals_key, ParamErrorKind::Invalid(e.to_string())))
}

fn bands(
    r: &Reader,
    key: &str,
    in1: &str,
    in1_scale: f64,
    values: &str,
    outside: &str,
    value_range: Range,
) -> Result<BandMap, ParamError> {
    let e1 = r.f64_array(&format!("{key}.{in1}"), None, SPEED_AXIS_RPM)?;
    let e2 = r.f64_array(
        &format!("{key}.pressure_bar_edges"),
        None,
        PRESSURE_AXIS_BAR,
    )?;
    let vals_key = format!("{key}.{values}");
    let n = e1.len().saturating_sub(1) * e2.len().saturating_sub(1);
    let vals = r.f64_array(&vals_key, Some(n), value_range)?;
    let outside = r.f64(&format!("{key}.{outside}"), value_range)?;
    let cols = e2.len().saturating_sub(1).max(1);
    BandMap::new(
        e1.iter().map(|v| v * in1_scale).collect(),
        e2.iter().map(|&v| bar_to_pa(v)).collect(),
        vals.chunks(cols).map(<[f64]>::to_vec).collect(),
        outside,
    )
    .map_err(|e| r.error(&vals_key, ParamErrorKind::Invalid(e.to_string())))
}

/// The engine's fuel map: speed (rpm) down the rows, brake torque across.
fn bsfc(r: &Reader, key: &str) -> Result<Table2, ParamError> {
    let rows = r.f64_array(&format!("{key}.speed_rpm"), None, SPEED_AXIS_RPM)?;
    let cols = r.f64_array(&format!("{key}.torque_nm"), None, Range::closed(0.0, 1.0e4))?;
    let vals_key = format!("{key}.values_g_per_kwh");
    let vals = r.f64_array(
        &vals_key,
        Some(rows.len() * cols.len()),
        Range::positive(1.0e4),
    )?;
    let grid = vals
        .chunks(cols.len().max(1))
        .map(<[f64]>::to_vec)
        .collect();
    Table2::new(rows.iter().map(|&n| rpm_to_rad_s(n)).collect(), cols, grid)
        .map_err(|e| r.error(&vals_key, ParamErrorKind::Invalid(e.to_string())))
}

/// Reads `machine.*` into plant parameters with the given vehicle model.
pub fn read_machine(r: &Reader, model: VehicleModel) -> Result<PlantParams, ParamError> {
    let rpm = rpm_to_rad_s(1.0);
    let e = "machine.engine";
    // A torque over engine speed: `{key}.speed_rpm` up to `rpm_max`, `{key}.torque_nm`.
    let torque_over_speed = |key: &str, rpm_max: f64| -> Result<Curve, ParamError> {
        let x = r.f64_array(
            &format!("{key}.speed_rpm"),
            None,
            Range::closed(0.0, rpm_max),
        )?;
        let y_key = format!("{key}.torque_nm");
        let y = r.f64_array(&y_key, Some(x.len()), Range::closed(0.0, 10_000.0))?;
        Curve::new(x.iter().map(|&n| rpm_to_rad_s(n)).collect(), y)
            .map_err(|err| r.error(&y_key, ParamErrorKind::Invalid(err.to_string())))
    };
    let torque_curve_nm = torque_over_speed(&format!("{e}.torque_curve"), 5000.0)?;
    let motoring_torque_nm = torque_over_speed(&format!("{e}.motoring_torque"), 10_000.0)?;
    let engine = EngineParams {
        speed_min_rad_s: rpm_to_rad_s(
            r.f64(&format!("{e}.speed_min_rpm"), Range::positive(5000.0))?,
        ),
        speed_max_rad_s: rpm_to_rad_s(
            r.f64(&format!("{e}.speed_max_rpm"), Range::positive(5000.0))?,
        ),
        torque_curve_nm,
        inertia_kg_m2: r.f64(&format!("{e}.inertia_kg_m2"), Range::positive(100.0))?,
        rate_limit_rad_s2: rpm_to_rad_s(
            r.f64(&format!("{e}.rate_limit_rpm_per_s"), Range::positive(1.0e5))?,
        ),
        governor_lag_s: r.f64(&format!("{e}.governor_lag_s"), Range::closed(0.0, 10.0))?,
        droop: r.f64(&format!("{e}.droop"), Range::above(0.0, 0.5))?,
        friction_torque_nm: r.f64(
            &format!("{e}.friction_torque_nm"),
            Range::closed(0.0, 1000.0),
        )?,
        motoring_torque_nm,
        stall_speed_rad_s: rpm_to_rad_s(
            r.f64(&format!("{e}.stall_speed_rpm"), Range::closed(0.0, 5000.0))?,
        ),
        bsfc_g_per_kwh: bsfc(r, &format!("{e}.bsfc"))?,
    };

    let p = "machine.pump";
    let pump = PumpParams {
        displacement_m3_per_rad: cc_per_rev_to_m3_per_rad(
            r.f64(&format!("{p}.displacement_cc"), Range::positive(5000.0))?,
        ),
        swash_time_constant_s: r.f64(
            &format!("{p}.swash_time_constant_s"),
            Range::above(0.0, 10.0),
        )?,
        swash_rate_limit_per_s: r.f64(
            &format!("{p}.swash_rate_limit_per_s"),
            Range::positive(1000.0),
        )?,
        cutoff_pressure_pa: bar_to_pa(r.f64(
            &format!("{p}.pressure_cutoff_bar"),
            Range::positive(10_000.0),
        )?),
        cutoff_band_pa: bar_to_pa(r.f64(
            &format!("{p}.pressure_cutoff_band_bar"),
            Range::above(0.0, 1000.0),
        )?),
        hydromechanical_efficiency: r
            .f64(&format!("{p}.hydromechanical_efficiency"), EFFICIENCY)?,
        volumetric_efficiency: table(
            r,
            &format!("{p}.volumetric_efficiency"),
            "pressure_bar",
            "stroke_percent",
            bar_to_pa(1.0),
            0.01,
        )?,
        volumetric_efficiency_bands: {
            // in1 is stroke in percent: scale to a fraction.
            let key = format!("{p}.volumetric_efficiency_bands");
            bands(
                r,
                &key,
                "stroke_percent_edges",
                0.01,
                "values",
                "outside",
                EFFICIENCY,
            )?
        },
    };

    let m = "machine.motor";
    let motor = MotorParams {
        displacement_m3_per_rad: cc_per_rev_to_m3_per_rad(
            r.f64(&format!("{m}.displacement_cc"), Range::positive(20_000.0))?,
        ),
        volumetric_efficiency: table(
            r,
            &format!("{m}.volumetric_efficiency"),
            "pressure_bar",
            "speed_rpm",
            bar_to_pa(1.0),
            rpm,
        )?,
        hydromechanical_efficiency: table(
            r,
            &format!("{m}.hydromechanical_efficiency"),
            "pressure_bar",
            "speed_rpm",
            bar_to_pa(1.0),
            rpm,
        )?,
        hydromechanical_efficiency_bands: bands(
            r,
            &format!("{m}.hydromechanical_efficiency_bands"),
            "speed_rpm_edges",
            rpm,
            "values",
            "outside",
            EFFICIENCY,
        )?,
    };

    let c = "machine.circuit";
    let circuit = CircuitParams {
        line_volume_m3: r.f64(&format!("{c}.line_volume_l"), Range::positive(1000.0))? * 1.0e-3,
        bulk_modulus_pa: r.f64(&format!("{c}.bulk_modulus_mpa"), Range::above(10.0, 3000.0))?
            * 1.0e6,
        charge_pressure_pa: bar_to_pa(
            r.f64(&format!("{c}.charge_bar"), Range::closed(0.0, 100.0))?,
        ),
        relief_pressure_pa: bar_to_pa(
            r.f64(&format!("{c}.relief_bar"), Range::above(20.0, 700.0))?,
        ),
        relief_gain_m3_s_pa: lpm_to_m3_s(r.f64(
            &format!("{c}.relief_gain_lpm_per_bar"),
            Range::above(0.01, 1.0e4),
        )?) / bar_to_pa(1.0),
        charge_valve_gain_m3_s_pa: lpm_to_m3_s(r.f64(
            &format!("{c}.charge_valve_gain_lpm_per_bar"),
            Range::above(0.01, 1.0e4),
        )?) / bar_to_pa(1.0),
        volumetric_loss: r.choice(
            &format!("{c}.volumetric_loss"),
            &[
                ("efficiency_maps", VolumetricLoss::EfficiencyMaps),
                ("lumped_leakage", VolumetricLoss::LumpedLeakage),
            ],
        )?,
        map_source: r.choice(
            &format!("{c}.map_source"),
            &[
                ("tables", MapSource::Tables),
                ("appendix_b", MapSource::AppendixB),
            ],
        )?,
        leakage_coefficient_m3_s_pa: bands(
            r,
            &format!("{c}.leakage_coefficient_bands"),
            "speed_rpm_edges",
            rpm,
            "values_m3_s_pa",
            "outside_m3_s_pa",
            Range::closed(0.0, 1.0e-8),
        )?,
    };

    let v = "machine.vehicle";
    let len = Range::positive(20.0);
    let vehicle = VehicleParams {
        mass_kg: r.f64(&format!("{v}.mass_kg"), Range::above(100.0, 100_000.0))?,
        wheel_radius_m: r.f64(&format!("{v}.wheel_radius_m"), Range::above(0.05, 5.0))?,
        wheel_inertia_kg_m2: r.f64(&format!("{v}.wheel_inertia_kg_m2"), Range::positive(1000.0))?,
        rolling_resistance: r.f64(&format!("{v}.rolling_resistance"), Range::closed(0.0, 0.5))?,
        rolling_smoothing_speed_mps: r.f64(
            &format!("{v}.rolling_smoothing_speed_mps"),
            Range::above(0.0, 1.0),
        )?,
        drag_area_m2: r.f64(&format!("{v}.drag_area_m2"), Range::closed(0.0, 50.0))?,
        air_density_kg_m3: r.f64(&format!("{v}.air_density_kg_m3"), Range::closed(0.0, 5.0))?,
        cog_height_m: r.f64(&format!("{v}.cog_height_m"), len)?,
        cog_to_front_axle_m: r.f64(&format!("{v}.cog_to_front_axle_m"), len)?,
        cog_to_rear_axle_m: r.f64(&format!("{v}.cog_to_rear_axle_m"), len)?,
        front_axle_to_joint_m: r.f64(&format!("{v}.front_axle_to_joint_m"), len)?,
        rear_axle_to_joint_m: r.f64(&format!("{v}.rear_axle_to_joint_m"), len)?,
        track_width_m: r.f64(&format!("{v}.track_width_m"), len)?,
        tire: TireParams {
            b: r.f64(&format!("{v}.tire.b"), Range::positive(100.0))?,
            c: r.f64(&format!("{v}.tire.c"), Range::above(0.0, 3.0))?,
            d: r.f64(&format!("{v}.tire.d"), Range::positive(3.0))?,
            slip_speed_floor_mps: r.f64(
                &format!("{v}.tire.slip_speed_floor_mps"),
                Range::above(0.01, 10.0),
            )?,
        },
        service_brake: ServiceBrakeParams {
            front_axle_torque_max_nm: r.f64(
                &format!("{v}.service_brake.front_axle_torque_max_nm"),
                Range::closed(0.0, 1.0e6),
            )?,
            rear_axle_torque_max_nm: r.f64(
                &format!("{v}.service_brake.rear_axle_torque_max_nm"),
                Range::closed(0.0, 1.0e6),
            )?,
            time_constant_s: r.f64(
                &format!("{v}.service_brake.time_constant_s"),
                Range::closed(0.0, 10.0),
            )?,
        },
    };

    let params = PlantParams::new(model, engine, pump, motor, circuit, vehicle);
    params.validate().map_err(|inc| {
        r.error(
            &format!("machine.{}", inc.key),
            ParamErrorKind::Invalid(inc.reason),
        )
    })?;
    Ok(params)
}

/// What the machine can physically do (`machine.limits.*`): a state
/// beyond it is a broken sensor or a forgery, refused by the controllers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateLimits {
    /// Highest engine speed (either sign beyond it is impossible).
    pub engine_speed_max_rad_s: f64,
    /// Highest wheel-motor speed, either direction.
    pub motor_speed_max_rad_s: f64,
    /// Highest differential pressure, either sign.
    pub dp_max_pa: f64,
}

/// The plant_sim node's settings beside the machine.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig {
    /// The machine.
    pub plant: PlantParams,
    /// Fixed integration step.
    pub step_s: f64,
    /// Largest articulation the operator's yaw rate may ask for (the frame's stop).
    pub max_articulation_rad: f64,
    /// Fastest articulation the steering can make, either way.
    pub max_articulation_rate_rad_s: f64,
    /// What a state can physically hold.
    pub limits: StateLimits,
}

/// Reads `machine.limits.*`; each limit must lie beyond what the machine
/// is made to do (the governed speed, the relief pressure).
fn read_limits(r: &Reader, p: &PlantParams) -> Result<StateLimits, ParamError> {
    let l = "machine.limits";
    let engine_key = format!("{l}.engine_speed_max_rpm");
    let dp_key = format!("{l}.dp_max_bar");
    let limits = StateLimits {
        engine_speed_max_rad_s: rpm_to_rad_s(r.f64(&engine_key, Range::positive(20_000.0))?),
        motor_speed_max_rad_s: rpm_to_rad_s(r.f64(
            &format!("{l}.motor_speed_max_rpm"),
            Range::positive(20_000.0),
        )?),
        dp_max_pa: bar_to_pa(r.f64(&dp_key, Range::positive(10_000.0))?),
    };
    if limits.engine_speed_max_rad_s <= p.engine.speed_max_rad_s {
        return Err(r.error(
            &engine_key,
            ParamErrorKind::Invalid("must be above machine.engine.speed_max_rpm".into()),
        ));
    }
    if limits.dp_max_pa <= p.circuit.relief_pressure_pa {
        return Err(r.error(
            &dp_key,
            ParamErrorKind::Invalid("must be above machine.circuit.relief_bar".into()),
        ));
    }
    Ok(limits)
}

/// Reads `machine.*`, `model`, `step_s`, `max_articulation_deg` and
/// `max_articulation_rate_deg_s`.
pub fn read_plant(r: &Reader) -> Result<PlantConfig, ParamError> {
    let model = r.choice(
        "model",
        &[
            ("simplified", VehicleModel::Simplified),
            ("elaborated", VehicleModel::Elaborated),
        ],
    )?;
    let plant = read_machine(r, model)?;
    let step_s = r.f64("step_s", Range::closed(1.0e-5, 0.01))?;
    let max_articulation_rad = deg_to_rad(r.f64("max_articulation_deg", Range::closed(0.0, 60.0))?);
    let max_articulation_rate_rad_s =
        deg_to_rad(r.f64("max_articulation_rate_deg_s", Range::positive(360.0))?);
    let limits = read_limits(r, &plant)?;
    Ok(PlantConfig {
        plant: plant.with_step(step_s),
        step_s,
        max_articulation_rad,
        max_articulation_rate_rad_s,
        limits,
    })
}
