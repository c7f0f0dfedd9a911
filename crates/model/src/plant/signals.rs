//! What a plant step reads and gives: state, input, output.

use crate::params::PlantParams;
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
    /// Service-brake torque the actuator applies, all four wheels together
    /// (it lags the command; each wheel's friction opposes its rotation).
    pub brake_torque_nm: f64,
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
            brake_torque_nm: 0.0,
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
            self.brake_torque_nm,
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
    /// Service-brake torque commanded, all four wheels together (0 releases;
    /// negative and non-finite values release, more than the brakes hold
    /// is held at their capacity).
    pub service_brake_nm: f64,
    /// A resistance along the path besides grade, rolling and air (a pile
    /// the bucket is pushed into), opposing the motion; 0 without one.
    pub resistance_n: f64,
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
            service_brake_nm: 0.0,
            resistance_n: 0.0,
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
    /// Service-brake torque on each wheel, signed like the wheel's speed
    /// (it opposes the rotation).
    pub brake_torque_nm: [f64; 4],
    /// Heat the service brakes take in (all wheels, never negative).
    pub brake_power_w: f64,
}
