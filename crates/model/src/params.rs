//! Plant parameters in SI units. Built and range-checked by `wl-params`
//! from `config/iha_machine.yaml`; [`PlantParams::validate`] holds the
//! rules that relate several values, so run-time changes use them too.

use crate::map::{BandMap, Curve, Table2};
use serde::{Deserialize, Serialize};

/// Which vehicle model the plant integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehicleModel {
    /// One wheel carrying the whole machine, no slip (thesis 2.9).
    Simplified,
    /// Four wheels, load transfer, tire slip, articulated steering (thesis 2.10-2.11).
    Elaborated,
}

impl VehicleModel {
    /// Both models.
    pub const ALL: [VehicleModel; 2] = [VehicleModel::Simplified, VehicleModel::Elaborated];

    /// Name as written in parameter files, scenarios and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            VehicleModel::Simplified => "simplified",
            VehicleModel::Elaborated => "elaborated",
        }
    }

    /// Parses a name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// How volumetric losses are accounted for. The two describe the same
/// leakage, so exactly one is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VolumetricLoss {
    /// Pump and motor volumetric efficiency maps (thesis Tables 1-2).
    EfficiencyMaps,
    /// One lumped leakage path `Q = C_t·Δp` (thesis Appendix B); the units are then ideal.
    LumpedLeakage,
}

/// Which form of the efficiency maps is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapSource {
    /// Bilinear interpolation in the thesis's Tables 1-3.
    Tables,
    /// The piecewise-constant band maps of the thesis's Simulink model (Appendix B).
    /// Appendix B has no motor volumetric map, so Table 1 stays in use for it.
    AppendixB,
}

/// Diesel engine with its speed governor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EngineParams {
    /// Lowest governed speed (thesis: 1000 rpm).
    pub speed_min_rad_s: f64,
    /// Highest governed speed (thesis: 2200 rpm).
    pub speed_max_rad_s: f64,
    /// Full-load torque against speed (assumed shape giving 100 kW near 2000 rpm).
    pub torque_curve_nm: Curve,
    /// Engine, flywheel and pump rotating inertia.
    pub inertia_kg_m2: f64,
    /// Governor setpoint rate limit (thesis fig. 34: 1000→2000 rpm in about 2 s).
    pub rate_limit_rad_s2: f64,
    /// First-order lag of the governor setpoint.
    pub governor_lag_s: f64,
    /// Proportional-governor droop: speed lost at rated torque, fraction of max speed.
    pub droop: f64,
    /// Friction and auxiliary drag torque.
    pub friction_torque_nm: f64,
    /// The engine's own drag with the fuel cut (friction and pumping),
    /// against speed: what it absorbs beyond the auxiliaries when the pump
    /// drives it (hydrostatic braking); the governor's torque goes down to
    /// minus this.
    pub motoring_torque_nm: Curve,
    /// Below this speed the engine stalls and stays stalled.
    pub stall_speed_rad_s: f64,
    /// Brake-specific fuel consumption, g/kWh, over (engine speed rad/s,
    /// brake torque N·m): an assumed map of the usual diesel shape, for the
    /// fuel figures and the fuel-aware optimiser (it does not act on the physics).
    pub bsfc_g_per_kwh: Table2,
}

impl EngineParams {
    /// Fuel mass flow (g/s) at speed `w` delivering brake torque `torque_nm`
    /// (no fuel when the engine is motored or stopped).
    pub fn fuel_rate_g_s(&self, w_rad_s: f64, torque_nm: f64) -> f64 {
        let power_w = (torque_nm * w_rad_s).max(0.0);
        if !power_w.is_finite() {
            return 0.0;
        }
        self.bsfc_g_per_kwh.eval(w_rad_s, torque_nm) * power_w / 3.6e6
    }
}

impl EngineParams {
    /// Governor gain (N·m per rad/s) that gives the configured droop.
    pub fn governor_gain_nm_s(&self) -> f64 {
        self.torque_curve_nm.max_y() / (self.droop * self.speed_max_rad_s)
    }
}

/// Variable-displacement pump.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PumpParams {
    /// Full displacement.
    pub displacement_m3_per_rad: f64,
    /// Swash-plate first-order time constant.
    pub swash_time_constant_s: f64,
    /// Largest swash-plate speed, fraction of full stroke per second.
    pub swash_rate_limit_per_s: f64,
    /// Pressure compensator: above this differential pressure the pump's own
    /// regulator takes stroke away, whatever the command, so a stalled
    /// machine does not hold the relief open.
    pub cutoff_pressure_pa: f64,
    /// Pressure rise above the cut-off over which the stroke the
    /// compensator allows falls from full to zero.
    pub cutoff_band_pa: f64,
    /// Hydro-mechanical efficiency (not in the thesis; constant, assumed).
    pub hydromechanical_efficiency: f64,
    /// Table 2: rows differential pressure (Pa), columns stroke (fraction 0..1).
    pub volumetric_efficiency: Table2,
    /// Appendix B: bands of stroke (fraction) × pressure (Pa).
    pub volumetric_efficiency_bands: BandMap,
}

/// One of the four identical fixed-displacement wheel motors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotorParams {
    /// Full displacement (the half setting is half of it).
    pub displacement_m3_per_rad: f64,
    /// Table 1: rows differential pressure (Pa), columns motor speed (rad/s).
    pub volumetric_efficiency: Table2,
    /// Table 3: rows differential pressure (Pa), columns motor speed (rad/s).
    pub hydromechanical_efficiency: Table2,
    /// Appendix B: bands of motor speed (rad/s) × pressure (Pa).
    pub hydromechanical_efficiency_bands: BandMap,
}

/// The closed hydraulic circuit: two lines, charge circuit, cross-port reliefs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CircuitParams {
    /// Oil volume of each line (pump port to the four motor ports).
    pub line_volume_m3: f64,
    /// Effective bulk modulus of oil, hoses and entrained air.
    pub bulk_modulus_pa: f64,
    /// Charge pressure that holds the low line (thesis: 20 bar).
    pub charge_pressure_pa: f64,
    /// Cross-port relief setting on the differential pressure (thesis: 350 bar).
    pub relief_pressure_pa: f64,
    /// Relief flow per pascal above its setting.
    pub relief_gain_m3_s_pa: f64,
    /// Charge check and flushing valve flow per pascal off charge pressure.
    pub charge_valve_gain_m3_s_pa: f64,
    /// Which volumetric loss model is used.
    pub volumetric_loss: VolumetricLoss,
    /// Which efficiency map form is used.
    pub map_source: MapSource,
    /// Appendix B lumped leakage coefficient: bands of mean motor speed (rad/s) × pressure (Pa).
    pub leakage_coefficient_m3_s_pa: BandMap,
}

impl CircuitParams {
    /// Hydraulic capacitance of one line, `V/β`.
    pub fn line_capacitance_m3_pa(&self) -> f64 {
        self.line_volume_m3 / self.bulk_modulus_pa
    }
}

/// Magic-formula tire, `F = F_z μ D sin(C atan(B s))`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TireParams {
    /// Stiffness factor B.
    pub b: f64,
    /// Shape factor C.
    pub c: f64,
    /// Peak factor D (scales the surface friction μ).
    pub d: f64,
    /// Slip-ratio denominator floor: below this ground speed the slip ratio
    /// becomes a slip velocity over a constant, so standstill is not singular.
    pub slip_speed_floor_mps: f64,
}

/// Machine body, wheels and frame geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleParams {
    /// Operating mass (thesis: nearly 4 t).
    pub mass_kg: f64,
    /// Tire effective rolling radius.
    pub wheel_radius_m: f64,
    /// Inertia of one wheel with its motor.
    pub wheel_inertia_kg_m2: f64,
    /// Rolling resistance coefficient (thesis: 0.01-0.04).
    pub rolling_resistance: f64,
    /// Speed over which rolling resistance builds up from zero (smooth Coulomb).
    pub rolling_smoothing_speed_mps: f64,
    /// Aerodynamic drag area C_d·A (thesis: negligible).
    pub drag_area_m2: f64,
    /// Air density.
    pub air_density_kg_m3: f64,
    /// Centre-of-gravity height above ground.
    pub cog_height_m: f64,
    /// CoG to front axle, along the frame.
    pub cog_to_front_axle_m: f64,
    /// CoG to rear axle, along the frame.
    pub cog_to_rear_axle_m: f64,
    /// Front axle to articulation joint.
    pub front_axle_to_joint_m: f64,
    /// Rear axle to articulation joint.
    pub rear_axle_to_joint_m: f64,
    /// Wheel track (centre to centre).
    pub track_width_m: f64,
    /// Tire curve.
    pub tire: TireParams,
    /// Service brakes on the wheels.
    pub service_brake: ServiceBrakeParams,
}

/// The service brakes: a friction brake in each axle (both wheels of an
/// axle alike), applied by one hydraulic actuator. The commanded torque is
/// the total at the wheels; the axles share it in proportion to their
/// capacities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ServiceBrakeParams {
    /// Largest brake torque of the front axle (both wheels together).
    pub front_axle_torque_max_nm: f64,
    /// Largest brake torque of the rear axle (both wheels together).
    pub rear_axle_torque_max_nm: f64,
    /// First-order time constant of the actuator (brake pressure build-up).
    pub time_constant_s: f64,
}

impl ServiceBrakeParams {
    /// Largest total brake torque, both axles.
    pub fn torque_max_nm(&self) -> f64 {
        self.front_axle_torque_max_nm + self.rear_axle_torque_max_nm
    }

    /// Each wheel's share of the total brake torque (front left, front
    /// right, rear left, rear right; they sum to one).
    pub fn wheel_shares(&self) -> [f64; 4] {
        let total = self.torque_max_nm();
        if total <= 0.0 {
            return [0.25; 4];
        }
        let f = 0.5 * self.front_axle_torque_max_nm / total;
        let r = 0.5 * self.rear_axle_torque_max_nm / total;
        [f, f, r, r]
    }
}

/// Everything the plant step needs.
///
/// Built with [`PlantParams::new`]; [`PlantParams::with_step`] then works
/// out once what the step would otherwise recompute at every call.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantParams {
    /// Vehicle model to integrate.
    pub model: VehicleModel,
    /// Engine.
    pub engine: EngineParams,
    /// Pump.
    pub pump: PumpParams,
    /// Wheel motor.
    pub motor: MotorParams,
    /// Hydraulic circuit.
    pub circuit: CircuitParams,
    /// Vehicle.
    pub vehicle: VehicleParams,
    /// Factors for one step size, see [`PlantParams::with_step`].
    #[serde(skip)]
    step_factors: StepFactors,
}

/// The per-step decay `exp(-dt/τ)` of the two first-order lags (governor
/// setpoint, swash plate) for one step size, stored with the values it was
/// computed from. [`PlantParams::lag_decays`] uses it only while those still
/// match, so a changed time constant or step size can never make it stale:
/// the step then computes the decays itself, as it does without it.
#[derive(Debug, Clone, Copy, Default)]
struct StepFactors {
    dt_s: f64,
    governor_lag_s: f64,
    swash_time_constant_s: f64,
    brake_time_constant_s: f64,
    governor_decay: f64,
    swash_decay: f64,
    brake_decay: f64,
}

/// A cache is not part of what a parameter set is.
impl PartialEq for StepFactors {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// `exp(-dt/τ)` of the lags: the governor's, the swash plate's and the
/// service-brake actuator's (0 for a lag of zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LagDecays {
    pub(crate) governor: f64,
    pub(crate) swash: f64,
    pub(crate) brake: f64,
}

fn decay(dt_s: f64, tau_s: f64) -> f64 {
    if tau_s > 0.0 {
        (-dt_s / tau_s).exp()
    } else {
        0.0
    }
}

fn lag_decays(e: &EngineParams, pump: &PumpParams, v: &VehicleParams, dt_s: f64) -> LagDecays {
    LagDecays {
        governor: decay(dt_s, e.governor_lag_s),
        swash: (-dt_s / pump.swash_time_constant_s).exp(),
        brake: decay(dt_s, v.service_brake.time_constant_s),
    }
}

/// A rule that relates several parameters was broken.
#[derive(Debug, Clone, PartialEq)]
pub struct Inconsistent {
    /// Parameter path (as in the YAML) that the rule is reported against.
    pub key: &'static str,
    /// What is wrong.
    pub reason: String,
}

impl PlantParams {
    /// Collects the parts; run [`PlantParams::validate`] on the result.
    pub fn new(
        model: VehicleModel,
        engine: EngineParams,
        pump: PumpParams,
        motor: MotorParams,
        circuit: CircuitParams,
        vehicle: VehicleParams,
    ) -> Self {
        Self {
            model,
            engine,
            pump,
            motor,
            circuit,
            vehicle,
            step_factors: StepFactors::default(),
        }
    }

    /// The same parameters, prepared for steps of `dt_s`: the lag decays,
    /// two exponentials per step otherwise, are computed here once. Steps of
    /// another size, or after a time constant is changed, still work: they
    /// compute the decays themselves, so the result never differs.
    pub fn with_step(mut self, dt_s: f64) -> Self {
        let d = lag_decays(&self.engine, &self.pump, &self.vehicle, dt_s);
        self.step_factors = StepFactors {
            dt_s,
            governor_lag_s: self.engine.governor_lag_s,
            swash_time_constant_s: self.pump.swash_time_constant_s,
            brake_time_constant_s: self.vehicle.service_brake.time_constant_s,
            governor_decay: d.governor,
            swash_decay: d.swash,
            brake_decay: d.brake,
        };
        self
    }

    /// `exp(-dt/τ)` of the lags for a step of `dt_s`: the prepared values
    /// when they were computed from the current time constants and this
    /// step size, else computed now.
    #[inline]
    pub(crate) fn lag_decays(&self, dt_s: f64) -> LagDecays {
        let f = &self.step_factors;
        if dt_s == f.dt_s
            && self.engine.governor_lag_s == f.governor_lag_s
            && self.pump.swash_time_constant_s == f.swash_time_constant_s
            && self.vehicle.service_brake.time_constant_s == f.brake_time_constant_s
        {
            LagDecays {
                governor: f.governor_decay,
                swash: f.swash_decay,
                brake: f.brake_decay,
            }
        } else {
            lag_decays(&self.engine, &self.pump, &self.vehicle, dt_s)
        }
    }

    /// Checks the rules between parameters; single-value ranges are checked
    /// where the value is read.
    pub fn validate(&self) -> Result<(), Inconsistent> {
        let e = &self.engine;
        if e.speed_min_rad_s >= e.speed_max_rad_s {
            return Err(Inconsistent {
                key: "engine.speed_min_rpm",
                reason: "must be below engine.speed_max_rpm".into(),
            });
        }
        if e.stall_speed_rad_s >= e.speed_min_rad_s {
            return Err(Inconsistent {
                key: "engine.stall_speed_rpm",
                reason: "must be below engine.speed_min_rpm".into(),
            });
        }
        if e.torque_curve_nm.y().iter().any(|&t| t <= 0.0) {
            return Err(Inconsistent {
                key: "engine.torque_curve.torque_nm",
                reason: "full-load torque must be positive at every point".into(),
            });
        }
        let c = &self.circuit;
        if c.relief_pressure_pa <= c.charge_pressure_pa {
            return Err(Inconsistent {
                key: "circuit.relief_bar",
                reason: "must be above circuit.charge_bar".into(),
            });
        }
        let v = &self.vehicle;
        if v.tire.b * v.tire.c <= 0.0 {
            return Err(Inconsistent {
                key: "vehicle.tire.b",
                reason: "B·C must be positive so traction rises with slip".into(),
            });
        }
        if v.service_brake.torque_max_nm() <= 0.0 {
            return Err(Inconsistent {
                key: "vehicle.service_brake.front_axle_torque_max_nm",
                reason: "the two axles' brake torques must not both be zero".into(),
            });
        }
        if v.cog_height_m >= v.cog_to_front_axle_m + v.cog_to_rear_axle_m {
            return Err(Inconsistent {
                key: "vehicle.cog_height_m",
                reason: "must be below the wheelbase, or the machine tips at modest grades".into(),
            });
        }
        Ok(())
    }
}
