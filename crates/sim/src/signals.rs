//! The values that pass between the world, the driver and the trace: what
//! the driver observes at a control tick, what it commands, and the sample
//! recorded at each output step. A leaf: the world, the runner, the fault
//! injector and the trace all use these and none of them is used here.

use crate::faults::Injected;
use serde::Serialize;
use wl_control::Faults;
use wl_model::{PlantInput, PlantOutput, PlantState};

/// What the control stack reads of the machine at a control tick, with the
/// operator's setpoint in the form `S` says: a [`PlantReading`] has none yet
/// (the plant values a controller node decodes from `/joint_states`), an
/// [`Observation`] carries it as it arrived ([`OfferedSetpoint`]: the value,
/// and whether a message came at all), a [`StackInput`] as the setpoint
/// guard let it through ([`GuardedSetpoint`]). The stack only ever takes the
/// guarded form, so an unchecked setpoint cannot reach it;
/// [`Reading::with_setpoint`] is the one place that turns one into another.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Reading<S> {
    /// Simulated time of the plant state (the guards' clock).
    pub t_s: f64,
    /// The operator's speed setpoint.
    pub setpoint: S,
    /// Wheel-motor speeds (encoders on the motors).
    pub motor_speed_rad_s: [f64; 4],
    /// Engine speed.
    pub engine_speed_rad_s: f64,
    /// Measured differential pressure.
    pub dp_pa: f64,
    /// Measured pitch (IMU).
    pub pitch_rad: f64,
    /// Path position (odometry); NaN when unknown (the look-ahead then rests).
    pub distance_m: f64,
    /// Measured pump stroke (swash-plate position; a restarted controller
    /// starts from it).
    pub stroke: f64,
    /// Age of the pitch reading (0: fresh; grows while the IMU is out; ∞:
    /// none yet).
    pub imu_age_s: f64,
    /// The plant values are a fresh measurement (false: the last ones, held).
    pub state_fresh: bool,
}

/// The operator's setpoint as it arrived at a tick, not yet checked.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OfferedSetpoint {
    /// The value asked for (may be invalid: the setpoint guard decides).
    pub mps: f64,
    /// A setpoint message arrived for this tick (false: the last value is
    /// repeated and the guard's deadman runs on).
    pub received: bool,
}

/// The setpoint the setpoint guard let through (`wl_control::SetpointGuard`):
/// validated, rate limited, or the safe one after a loss.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GuardedSetpoint {
    /// The speed setpoint the stack tracks.
    pub mps: f64,
}

/// The plant values of a state, before any setpoint is attached.
pub type PlantReading = Reading<()>;

/// What the driver's sensors see at a control tick, the setpoint as it came.
pub type Observation = Reading<OfferedSetpoint>;

/// What both halves of the control stack read at a tick: the plant values
/// and the guarded setpoint.
pub type StackInput = Reading<GuardedSetpoint>;

impl<S> Reading<S> {
    /// The same plant values with the setpoint `setpoint`.
    pub fn with_setpoint<T>(self, setpoint: T) -> Reading<T> {
        Reading {
            t_s: self.t_s,
            setpoint,
            motor_speed_rad_s: self.motor_speed_rad_s,
            engine_speed_rad_s: self.engine_speed_rad_s,
            dp_pa: self.dp_pa,
            pitch_rad: self.pitch_rad,
            distance_m: self.distance_m,
            stroke: self.stroke,
            imu_age_s: self.imu_age_s,
            state_fresh: self.state_fresh,
        }
    }

    /// Mean wheel-motor speed, the scheduling and feedback variable.
    pub fn mean_motor_speed_rad_s(&self) -> f64 {
        self.motor_speed_rad_s.iter().sum::<f64>() / 4.0
    }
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
    /// Service-brake torque, all four wheels together (0: released).
    pub service_brake_nm: f64,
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
    /// Heat the service brakes took in so far.
    pub brake_energy_j: f64,
    /// Fuel burnt so far (the engine's BSFC map at its speed and torque).
    pub fuel_g: f64,
    /// The scenario's fault windows open at the sample's time.
    pub faults_injected: Injected,
}
