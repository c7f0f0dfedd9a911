//! The values that pass between the world, the driver and the trace: what
//! the driver observes at a control tick, what it commands, and the sample
//! recorded at each output step. A leaf: the world, the runner, the fault
//! injector and the trace all use these and none of them is used here.

use crate::faults::Injected;
use serde::Serialize;
use wl_control::Faults;
use wl_model::{PlantInput, PlantOutput, PlantState};

/// What the driver's sensors see at a control tick.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observation {
    /// Simulated time.
    pub t_s: f64,
    /// Operator's speed setpoint.
    pub setpoint_mps: f64,
    /// Wheel-motor speeds (encoders on the motors).
    pub motor_speed_rad_s: [f64; 4],
    /// Engine speed.
    pub engine_speed_rad_s: f64,
    /// Measured differential pressure.
    pub dp_pa: f64,
    /// Measured pitch (IMU).
    pub pitch_rad: f64,
    /// Path position (odometry).
    pub distance_m: f64,
    /// Measured pump stroke (swash-plate position).
    pub stroke: f64,
    /// Age of the pitch reading (0: fresh; grows while the IMU is out).
    pub imu_age_s: f64,
    /// A setpoint message arrived for this tick.
    pub setpoint_received: bool,
    /// The plant state is a fresh measurement (false: the last one, held).
    pub state_fresh: bool,
}

/// Internal terms of the control stack, recorded in the trace.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ControlTerms {
    /// Shaped speed reference the loop tracks.
    pub reference_mps: f64,
    /// Stroke from the power-management optimiser.
    pub open_loop_stroke: f64,
    /// Proportional term.
    pub p: f64,
    /// Integral term.
    pub i: f64,
    /// Derivative term.
    pub d: f64,
    /// Feed-forward term.
    pub ff: f64,
    /// Gain region in use (0, 1, 2; −1 when there is no feedback).
    pub region: f64,
    /// Faults the guards reported at the tick (setpoint guard and
    /// controller guard), so the trace shows what was detected.
    pub faults: Faults,
}

/// Actuator commands.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Command {
    /// Engine governor setpoint.
    pub engine_speed_rad_s: f64,
    /// Pump stroke, fraction.
    pub stroke: f64,
    /// How the command was made.
    pub terms: ControlTerms,
}

/// One row of the trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sample {
    /// Plant state after the step.
    pub state: PlantState,
    /// Step outputs.
    pub out: PlantOutput,
    /// Inputs of the step.
    pub input: PlantInput,
    /// Setpoint at that time.
    pub setpoint_mps: f64,
    /// The command in force.
    pub command: Command,
    /// Energy delivered by the engine so far.
    pub engine_energy_j: f64,
    /// Energy dumped through the relief valves so far.
    pub relief_energy_j: f64,
    /// Fuel burnt so far (the engine's BSFC map at its speed and torque).
    pub fuel_g: f64,
    /// The scenario's fault windows open at the sample's time.
    pub faults_injected: Injected,
}
