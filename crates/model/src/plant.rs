//! The plant step: engine → pump → two-line circuit → four motors → vehicle.
//!
//! Integration is semi-implicit Euler in a fixed order (engine and swash,
//! then wheels and body with the old pressure, then the pressures with the
//! new speeds). The stiff parts are solved linearly implicitly: the tire
//! contact (slip stiffness can reach thousands of 1/s near standstill), the
//! relief, charge and flushing valves (modelled as flow paths, so their
//! flow is accounted for), and the governor. docs/model.md explains why.

use crate::params::{MapSource, PlantParams, VehicleModel, VehicleParams, VolumetricLoss};
use crate::units::GRAVITY_M_S2;
use serde::{Deserialize, Serialize};

/// Wheel order everywhere: front left, front right, rear left, rear right.
pub const WHEEL_NAMES: [&str; 4] = ["front_left", "front_right", "rear_left", "rear_right"];

/// Wheel-motor displacement setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MotorSetting {
    /// Full displacement: high torque, about 25 km/h top speed.
    #[default]
    Full,
    /// Half displacement: half the torque, about 50 km/h if power allows.
    Half,
}

impl MotorSetting {
    /// Fraction of full displacement.
    pub fn fraction(self) -> f64 {
        match self {
            MotorSetting::Full => 1.0,
            MotorSetting::Half => 0.5,
        }
    }
}

/// The plant state. Plain data, so it can be snapshotted and diffed.
/// `Default` is all zeros (a stopped engine); [`PlantState::at_rest`] is the usual start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct PlantState {
    /// Simulated time.
    pub t_s: f64,
    /// Engine crankshaft speed.
    pub engine_speed_rad_s: f64,
    /// Governor setpoint after the rate limit.
    pub governor_ref_rad_s: f64,
    /// Governor setpoint after the rate limit and the lag.
    pub governor_lagged_rad_s: f64,
    /// Latched once the engine falls below its stall speed.
    pub engine_stalled: bool,
    /// Actual swash-plate stroke, −1..1 (negative drives backwards).
    pub stroke: f64,
    /// Line A pressure (high when driving forwards), gauge.
    pub p_a_pa: f64,
    /// Line B pressure, gauge.
    pub p_b_pa: f64,
    /// Distance travelled along the path (terrain is looked up by it).
    pub distance_m: f64,
    /// Position in the odometry frame.
    pub x_m: f64,
    /// Position in the odometry frame.
    pub y_m: f64,
    /// Heading in the odometry frame.
    pub yaw_rad: f64,
    /// Machine speed along its path.
    pub speed_mps: f64,
    /// Acceleration of the last step (used for load transfer in the next).
    pub accel_mps2: f64,
    /// Wheel (= motor) speeds.
    pub wheel_speed_rad_s: [f64; 4],
}

impl PlantState {
    /// The machine standing on level ground, engine idling at its lowest governed speed.
    pub fn at_rest(p: &PlantParams) -> Self {
        let idle = p.engine.speed_min_rad_s;
        Self {
            t_s: 0.0,
            engine_speed_rad_s: idle,
            governor_ref_rad_s: idle,
            governor_lagged_rad_s: idle,
            engine_stalled: false,
            stroke: 0.0,
            p_a_pa: p.circuit.charge_pressure_pa,
            p_b_pa: p.circuit.charge_pressure_pa,
            distance_m: 0.0,
            x_m: 0.0,
            y_m: 0.0,
            yaw_rad: 0.0,
            speed_mps: 0.0,
            accel_mps2: 0.0,
            wheel_speed_rad_s: [0.0; 4],
        }
    }

    /// Differential pressure across the motors, A minus B.
    pub fn dp_pa(&self) -> f64 {
        self.p_a_pa - self.p_b_pa
    }

    /// True when every number in the state is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.t_s,
            self.engine_speed_rad_s,
            self.governor_ref_rad_s,
            self.governor_lagged_rad_s,
            self.stroke,
            self.p_a_pa,
            self.p_b_pa,
            self.distance_m,
            self.x_m,
            self.y_m,
            self.yaw_rad,
            self.speed_mps,
            self.accel_mps2,
        ]
        .iter()
        .chain(self.wheel_speed_rad_s.iter())
        .all(|v| v.is_finite())
    }
}

/// Commands and environment for one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlantInput {
    /// Engine governor setpoint; clamped to the governed range.
    pub engine_speed_cmd_rad_s: f64,
    /// Pump stroke setpoint, −1..1.
    pub stroke_cmd: f64,
    /// Motor displacement setting.
    pub motor_setting: MotorSetting,
    /// Articulation angle, positive turns left.
    pub articulation_rad: f64,
    /// Terrain pitch under the machine, uphill positive.
    pub pitch_rad: f64,
    /// Surface friction coefficient under each wheel.
    pub friction: [f64; 4],
}

impl PlantInput {
    /// A command on ordinary ground (μ = 0.8) going straight on level terrain.
    pub fn new(engine_speed_cmd_rad_s: f64, stroke_cmd: f64) -> Self {
        Self {
            engine_speed_cmd_rad_s,
            stroke_cmd,
            motor_setting: MotorSetting::Full,
            articulation_rad: 0.0,
            pitch_rad: 0.0,
            friction: [0.8; 4],
        }
    }
}

/// What the step computed besides the new state: every flow, torque and flag.
///
/// Flows are signed as seen by line A: positive into A for the pump, out of
/// A for motors, leakage and relief; `q_compress_a_m3_s = C·dp_A/dt`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct PlantOutput {
    /// Differential pressure after the step.
    pub dp_pa: f64,
    /// Pump flow delivered into line A.
    pub q_pump_a_m3_s: f64,
    /// Flow each motor draws from line A.
    pub q_motor_a_m3_s: [f64; 4],
    /// Lumped leakage drawn from line A (Appendix B model; zero otherwise).
    pub q_leak_a_m3_s: f64,
    /// Relief flow from A to B (negative: B to A).
    pub q_relief_a_m3_s: f64,
    /// Charge check/flushing valve flow into A (negative: flushed out).
    pub q_charge_a_m3_s: f64,
    /// Compressibility flow of line A.
    pub q_compress_a_m3_s: f64,
    /// Magnitude of the relief flow, either direction.
    pub relief_flow_m3_s: f64,
    /// A relief valve is passing flow.
    pub relief_open: bool,
    /// Torque the engine delivered.
    pub engine_torque_nm: f64,
    /// Torque the pump drew from the engine.
    pub pump_torque_nm: f64,
    /// Full-load torque available at the current speed.
    pub engine_torque_max_nm: f64,
    /// Mechanical power out of the engine.
    pub engine_power_w: f64,
    /// Hydraulic power out of the pump (Δp × delivered flow).
    pub hydraulic_power_w: f64,
    /// Power dumped through the relief valves.
    pub relief_power_w: f64,
    /// Engine is stalled.
    pub engine_stalled: bool,
    /// Governor is at full-load torque (the engine droops).
    pub engine_at_full_load: bool,
    /// Torque of each motor on its wheel.
    pub motor_torque_nm: [f64; 4],
    /// Slip ratio of each wheel (elaborated model; zero in the simplified).
    pub slip: [f64; 4],
    /// Longitudinal tire force of each wheel.
    pub tire_force_n: [f64; 4],
    /// Normal load of each wheel.
    pub normal_force_n: [f64; 4],
    /// Ground speed of each wheel's contact point along its own path.
    pub wheel_ground_speed_mps: [f64; 4],
}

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

/// Per-wheel ratio of contact-point path speed to the machine's mean path
/// speed, from the articulation angle (thesis 2.25-2.33): outer wheels run faster.
pub fn wheel_speed_ratios(p: &PlantParams, articulation_rad: f64) -> ([f64; 4], f64) {
    let v = &p.vehicle;
    let g = articulation_rad;
    if g.abs() < 1e-6 {
        return ([1.0; 4], 0.0);
    }
    let (lf, lr) = (v.front_axle_to_joint_m, v.rear_axle_to_joint_m);
    // Radii of the axle centres about the instantaneous centre.
    let rf = (lr + lf * g.cos()) / g.sin();
    let rr = (lf + lr * g.cos()) / g.sin();
    let b = 0.5 * v.track_width_m;
    // A left turn (g > 0) has the centre on the left: left wheels inside.
    let radii = [rf - b, rf + b, rr - b, rr + b].map(f64::abs);
    let mean = 0.5 * (rf.abs() + rr.abs());
    // Yaw rate per unit mean path speed: 1/mean radius, signed like g.
    (radii.map(|r| r / mean), g.signum() / mean)
}

/// What differs between the two vehicle models. [`step`] is generic over
/// it, so each model gets its own compiled step: the simplified one does its
/// per-wheel work once, without branching on the model at every use.
trait Vehicle {
    /// How many wheels the model tells apart: the simplified model turns all
    /// four alike, so per-wheel work is done once and copied.
    const DISTINCT_WHEELS: usize;
    /// Advances the wheels and the body by `dt`.
    fn advance(
        v: &VehicleParams,
        x: &PlantState,
        u: &PlantInput,
        loads: &Loads,
        motor_torque: &[f64; 4],
        ratios: &[f64; 4],
        dt: f64,
    ) -> VehicleStep;
}

struct Efficiencies {
    pump_volumetric: f64,
    motor_volumetric: [f64; 4],
    motor_hydromechanical: [f64; 4],
}

fn efficiencies<V: Vehicle>(
    p: &PlantParams,
    stroke: f64,
    dp_abs: f64,
    wheel: &[f64; 4],
) -> Efficiencies {
    let lumped = p.circuit.volumetric_loss == VolumetricLoss::LumpedLeakage;
    let bands = p.circuit.map_source == MapSource::AppendixB;
    let s = stroke.abs();
    let pump_volumetric = if lumped {
        1.0
    } else if bands {
        p.pump.volumetric_efficiency_bands.eval(s, dp_abs)
    } else {
        p.pump.volumetric_efficiency.eval(dp_abs, s)
    };
    let mut mv = [1.0; 4];
    let mut mh = [1.0; 4];
    for i in 0..V::DISTINCT_WHEELS {
        let n = wheel[i].abs();
        if !lumped {
            mv[i] = p.motor.volumetric_efficiency.eval(dp_abs, n);
        }
        mh[i] = if bands {
            p.motor.hydromechanical_efficiency_bands.eval(n, dp_abs)
        } else {
            p.motor.hydromechanical_efficiency.eval(dp_abs, n)
        };
    }
    // The simplified model turns all four wheels alike: copy the one lookup.
    for i in V::DISTINCT_WHEELS..4 {
        mv[i] = mv[0];
        mh[i] = mh[0];
    }
    Efficiencies {
        pump_volumetric,
        motor_volumetric: mv,
        motor_hydromechanical: mh,
    }
}

/// Torque on a shaft whose displacement is `d` under `dp`: the efficiency
/// reduces torque when the shaft is driven by oil and raises it when the
/// shaft drives the oil.
#[inline]
fn unit_torque(d: f64, dp: f64, eta: f64, motoring: bool) -> f64 {
    if motoring {
        d * dp * eta
    } else {
        d * dp / eta
    }
}

/// The vehicle after one step: new speeds and what the tires did.
struct VehicleStep {
    speed_mps: f64,
    wheel_speed_rad_s: [f64; 4],
    slip: [f64; 4],
    tire_force_n: [f64; 4],
    normal_force_n: [f64; 4],
    wheel_ground_speed_mps: [f64; 4],
}

/// Terrain and body forces common to both vehicle models.
struct Loads {
    /// Weight, `m·g`.
    mg: f64,
    cos_p: f64,
    /// Weight component along the path, uphill positive.
    grade_force: f64,
    /// Aerodynamic drag at the old speed.
    drag: f64,
}

/// The simplified model: one wheel carrying the whole machine, no slip (thesis 2.9).
struct OneWheel;

impl Vehicle for OneWheel {
    const DISTINCT_WHEELS: usize = 1;

    #[inline]
    fn advance(
        v: &VehicleParams,
        x: &PlantState,
        _u: &PlantInput,
        loads: &Loads,
        motor_torque: &[f64; 4],
        _ratios: &[f64; 4],
        dt: f64,
    ) -> VehicleStep {
        let r = v.wheel_radius_m;
        let j_eq = v.mass_kg * r * r + 4.0 * v.wheel_inertia_kg_m2;
        let (sg, _) = smooth_sign(x.speed_mps, v.rolling_smoothing_speed_mps);
        let rolling = v.rolling_resistance * loads.mg * loads.cos_p * sg;
        let torque: f64 = motor_torque.iter().sum();
        let w = x.wheel_speed_rad_s[0];
        let w_new = w + dt / j_eq * (torque - r * (loads.grade_force + rolling + loads.drag));
        let speed = r * w_new;
        VehicleStep {
            speed_mps: speed,
            wheel_speed_rad_s: [w_new; 4],
            slip: [0.0; 4],
            tire_force_n: [(torque / r - rolling) / 4.0; 4],
            normal_force_n: [loads.mg * loads.cos_p / 4.0; 4],
            wheel_ground_speed_mps: [speed; 4],
        }
    }
}

/// The elaborated model: four wheels with load transfer, tire slip and
/// articulated steering (thesis 2.10-2.11), the tire contact linearly implicit.
struct FourWheels;

impl Vehicle for FourWheels {
    const DISTINCT_WHEELS: usize = 4;

    #[inline]
    fn advance(
        v: &VehicleParams,
        x: &PlantState,
        u: &PlantInput,
        loads: &Loads,
        motor_torque: &[f64; 4],
        ratios: &[f64; 4],
        dt: f64,
    ) -> VehicleStep {
        let r = v.wheel_radius_m;
        let Loads {
            mg,
            cos_p,
            grade_force,
            drag,
        } = *loads;
        let wheelbase = v.cog_to_front_axle_m + v.cog_to_rear_axle_m;
        let along = grade_force + v.mass_kg * finite_or(x.accel_mps2, 0.0);
        let fz_front =
            ((mg * cos_p * v.cog_to_rear_axle_m - along * v.cog_height_m) / wheelbase).max(0.0);
        let fz_rear =
            ((mg * cos_p * v.cog_to_front_axle_m + along * v.cog_height_m) / wheelbase).max(0.0);
        let fz = [0.5 * fz_front, 0.5 * fz_front, 0.5 * fz_rear, 0.5 * fz_rear];
        let tire = &v.tire;
        let jw_dt = v.wheel_inertia_kg_m2 / dt;
        let mut slip = [0.0; 4];
        let (mut alpha, mut beta) = ([0.0; 4], [0.0; 4]);
        let (mut f0, mut df, mut dv0) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        for i in 0..4 {
            let ground = ratios[i] * x.speed_mps;
            let slip_dv = r * x.wheel_speed_rad_s[i] - ground;
            let denom = ground.abs().max(tire.slip_speed_floor_mps);
            let s = slip_dv / denom;
            let mu = finite_or(u.friction[i], 0.0).max(0.0);
            let peak = fz[i] * mu * tire.d;
            let bs = tire.b * s;
            let phi = tire.c * bs.atan();
            f0[i] = peak * phi.sin();
            // dF/d(slip velocity); the falling branch past the peak is left
            // explicit, so the implicit denominator never shrinks.
            df[i] = (peak * phi.cos() * tire.c * tire.b / (1.0 + bs * bs) / denom).max(0.0);
            dv0[i] = slip_dv;
            slip[i] = s;
            let (sg, dsg) = smooth_sign(x.wheel_speed_rad_s[i] * r, v.rolling_smoothing_speed_mps);
            let t_roll = r * v.rolling_resistance * fz[i] * sg;
            let dt_roll = r * v.rolling_resistance * fz[i] * dsg * r;
            let den = jw_dt + dt_roll + r * r * df[i];
            alpha[i] =
                ((jw_dt + dt_roll) * x.wheel_speed_rad_s[i] + motor_torque[i] - t_roll - r * f0[i]
                    + r * df[i] * dv0[i])
                    / den;
            beta[i] = r * df[i] * ratios[i] / den;
        }
        let m_dt = v.mass_kg / dt;
        let mut lhs = m_dt;
        let mut rhs = m_dt * x.speed_mps - grade_force - drag;
        for i in 0..4 {
            lhs += ratios[i] * ratios[i] * df[i] - ratios[i] * df[i] * r * beta[i];
            rhs += ratios[i] * (f0[i] - df[i] * dv0[i] + df[i] * r * alpha[i]);
        }
        let speed = rhs / lhs;
        let mut wheel_speed = [0.0; 4];
        let (mut tire_force, mut ground_speed) = ([0.0; 4], [0.0; 4]);
        for i in 0..4 {
            wheel_speed[i] = alpha[i] + beta[i] * speed;
            let dv_new = r * wheel_speed[i] - ratios[i] * speed;
            tire_force[i] = f0[i] + df[i] * (dv_new - dv0[i]);
            ground_speed[i] = ratios[i] * speed;
        }
        VehicleStep {
            speed_mps: speed,
            wheel_speed_rad_s: wheel_speed,
            slip,
            tire_force_n: tire_force,
            normal_force_n: fz,
            wheel_ground_speed_mps: ground_speed,
        }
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
    let (governor_decay, swash_decay) = p.lag_decays(dt);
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

    // ---- Motors and vehicle ---------------------------------------------------
    let v = &p.vehicle;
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
        drag: 0.5 * v.air_density_kg_m3 * v.drag_area_m2 * x.speed_mps * x.speed_mps.abs(),
    };
    let veh = V::advance(v, x, u, &loads, &motor_torque, &ratios, dt);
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
    };
    (state, out)
}

struct ValveFlows {
    /// Net relief flow A→B.
    relief_a_to_b: f64,
    /// Charge (positive) or flushing (negative) flow into A.
    charge_a: f64,
}

/// Solves the two line pressures with the valves implicit. The valves are
/// piecewise linear, so the solve guesses which are open, solves the 2×2
/// system and repeats until the guess holds (two or three passes at most).
fn solve_pressures(
    c: &crate::params::CircuitParams,
    pa: f64,
    pb: f64,
    qa: f64,
    qb: f64,
    dt: f64,
) -> (f64, f64, ValveFlows) {
    let cap_dt = c.line_capacitance_m3_pa() / dt;
    let (gc, gr) = (c.charge_valve_gain_m3_s_pa, c.relief_gain_m3_s_pa);
    let (pc, pr) = (c.charge_pressure_pa, c.relief_pressure_pa);
    // The shuttle connects the lower line to the flushing valve: that line is
    // held at charge pressure both ways; the other has only its check valve.
    let a_low = pa < pb;
    let (mut ga, mut gb);
    let (mut na, mut nb) = (pa + qa / cap_dt, pb + qb / cap_dt);
    for _ in 0..4 {
        ga = if a_low || na < pc { gc } else { 0.0 };
        gb = if !a_low || nb < pc { gc } else { 0.0 };
        let rel = na - nb;
        let (g_rel, p_rel) = if rel > pr {
            (gr, pr)
        } else if rel < -pr {
            (gr, -pr)
        } else {
            (0.0, 0.0)
        };
        // Row A: (C/dt + ga + g_rel) pa' - g_rel pb' = C/dt pa + qa + ga pc + g_rel p_rel
        // Row B: -g_rel pa' + (C/dt + gb + g_rel) pb' = C/dt pb + qb + gb pc - g_rel p_rel
        let m11 = cap_dt + ga + g_rel;
        let m22 = cap_dt + gb + g_rel;
        let m12 = -g_rel;
        let r1 = cap_dt * pa + qa + ga * pc + g_rel * p_rel;
        let r2 = cap_dt * pb + qb + gb * pc - g_rel * p_rel;
        let inv_det = 1.0 / (m11 * m22 - m12 * m12);
        let sa = (r1 * m22 - m12 * r2) * inv_det;
        let sb = (m11 * r2 - m12 * r1) * inv_det;
        let same_guess = (ga > 0.0) == (a_low || sa < pc)
            && (gb > 0.0) == (!a_low || sb < pc)
            && (g_rel > 0.0) == ((sa - sb).abs() > pr);
        na = sa;
        nb = sb;
        if same_guess {
            break;
        }
    }
    let charge_a = if a_low || na < pc {
        gc * (pc - na)
    } else {
        0.0
    };
    let rel = na - nb;
    let relief_a_to_b = if rel > pr {
        gr * (rel - pr)
    } else if rel < -pr {
        gr * (rel + pr)
    } else {
        0.0
    };
    (
        na,
        nb,
        ValveFlows {
            relief_a_to_b,
            charge_a,
        },
    )
}
