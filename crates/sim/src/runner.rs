//! The fixed-step batch runner: terrain and profiles in, plant stepped,
//! a driver (fixed commands or the control stack) sampled at its period.

use crate::scenario::{Commands, Scenario};
use serde::Serialize;
use wl_model::{step, PlantInput, PlantOutput, PlantParams, PlantState};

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

/// Anything that turns observations into commands at a fixed period.
pub trait Driver {
    /// One control tick.
    fn command(&mut self, obs: &Observation) -> Command;
}

/// Drives the plant from the scenario's fixed command profiles.
pub struct FixedDriver<'a>(pub &'a Commands);

impl Driver for FixedDriver<'_> {
    fn command(&mut self, obs: &Observation) -> Command {
        Command {
            engine_speed_rad_s: self.0.engine_speed_rad_s.at(obs.t_s),
            stroke: self.0.stroke.at(obs.t_s),
            terms: ControlTerms {
                region: -1.0,
                ..ControlTerms::default()
            },
        }
    }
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
}

/// A whole run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trace {
    /// Samples at the output period.
    pub samples: Vec<Sample>,
    /// Integration step used.
    pub step_s: f64,
    /// Control period used.
    pub control_period_s: f64,
}

/// Step sizes of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Plant integration step.
    pub step_s: f64,
    /// Driver period (a multiple of the step).
    pub control_period_s: f64,
}

/// Runs `scn` to its end. `progress` gets the finished fraction now and then.
pub fn run(
    scn: &Scenario,
    plant: &PlantParams,
    timing: Timing,
    driver: &mut dyn Driver,
    progress: &mut dyn FnMut(f64),
) -> Trace {
    let dt = timing.step_s;
    let n_steps = (scn.duration_s / dt).round() as u64;
    let ctrl_every = ((timing.control_period_s / dt).round() as u64).max(1);
    let out_every = ((scn.output_period_s / dt).round() as u64).max(1);
    let progress_every = (n_steps / 100).max(1);
    let v = &plant.vehicle;
    let (ahead, behind) = (v.cog_to_front_axle_m, v.cog_to_rear_axle_m);

    let mut x = PlantState::at_rest(plant);
    let mut out = PlantOutput {
        dp_pa: x.dp_pa(),
        ..PlantOutput::default()
    };
    let mut cmd = Command {
        engine_speed_rad_s: x.engine_speed_rad_s,
        stroke: 0.0,
        terms: ControlTerms::default(),
    };
    let (mut engine_energy_j, mut relief_energy_j) = (0.0, 0.0);
    let mut samples = Vec::with_capacity((n_steps / out_every + 1) as usize);
    for k in 0..n_steps {
        let t = k as f64 * dt;
        let pitch = scn.terrain.machine_pitch(x.distance_m, ahead, behind);
        let setpoint = scn.setpoint_mps.at(t);
        if k % ctrl_every == 0 {
            let obs = Observation {
                t_s: t,
                setpoint_mps: setpoint,
                motor_speed_rad_s: x.wheel_speed_rad_s,
                engine_speed_rad_s: x.engine_speed_rad_s,
                dp_pa: out.dp_pa,
                pitch_rad: pitch,
                distance_m: x.distance_m,
            };
            cmd = driver.command(&obs);
        }
        let input = PlantInput {
            engine_speed_cmd_rad_s: cmd.engine_speed_rad_s,
            stroke_cmd: cmd.stroke,
            motor_setting: scn.motor_setting,
            articulation_rad: scn.articulation_rad.at(t),
            pitch_rad: pitch,
            friction: scn.friction_at(x.distance_m, ahead, behind),
        };
        let (nx, o) = step(plant, &x, &input, dt);
        engine_energy_j += o.engine_power_w * dt;
        relief_energy_j += o.relief_power_w * dt;
        x = nx;
        out = o;
        if (k + 1) % out_every == 0 {
            samples.push(Sample {
                state: x.clone(),
                out: out.clone(),
                input,
                setpoint_mps: setpoint,
                command: cmd,
                engine_energy_j,
                relief_energy_j,
            });
        }
        if k % progress_every == 0 {
            progress(k as f64 / n_steps as f64);
        }
    }
    progress(1.0);
    Trace {
        samples,
        step_s: dt,
        control_period_s: ctrl_every as f64 * dt,
    }
}
