//! The fixed-step batch runner: terrain and profiles in, plant stepped,
//! a driver (fixed commands or the control stack) sampled at its period.

use crate::faults::Injected;
use crate::scenario::{Commands, Scenario};
use crate::world::World;
use serde::Serialize;
use wl_control::Faults;
use wl_model::{PlantInput, PlantOutput, PlantParams, PlantState};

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
    /// Fuel burnt so far (the engine's BSFC map at its speed and torque).
    pub fuel_g: f64,
    /// The scenario's fault windows open at the sample's time.
    pub faults_injected: Injected,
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

/// Where a run's samples go, one at a time and in time order, as the run
/// makes them: the CSV writer, the summary, the plots' decimators, or a
/// `Vec` when the caller wants them all. Streaming sinks keep a run of any
/// length in bounded memory.
pub trait SampleSink {
    /// The next sample.
    fn sample(&mut self, s: &Sample);
}

impl SampleSink for Vec<Sample> {
    fn sample(&mut self, s: &Sample) {
        self.push(s.clone());
    }
}

impl<T: SampleSink + ?Sized> SampleSink for &mut T {
    fn sample(&mut self, s: &Sample) {
        (**self).sample(s);
    }
}

impl<A: SampleSink, B: SampleSink> SampleSink for (A, B) {
    fn sample(&mut self, s: &Sample) {
        self.0.sample(s);
        self.1.sample(s);
    }
}

impl<A: SampleSink, B: SampleSink, C: SampleSink> SampleSink for (A, B, C) {
    fn sample(&mut self, s: &Sample) {
        self.0.sample(s);
        self.1.sample(s);
        self.2.sample(s);
    }
}

/// What a streamed run reports besides its samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunInfo {
    /// Integration step used.
    pub step_s: f64,
    /// Control period used.
    pub control_period_s: f64,
    /// Samples handed to the sink.
    pub samples: u64,
}

/// Runs `scn` to its end. `progress` gets the finished fraction now and then.
pub fn run(
    scn: &Scenario,
    plant: &PlantParams,
    timing: Timing,
    driver: &mut dyn Driver,
    progress: &mut dyn FnMut(f64),
) -> Trace {
    let mut samples = Vec::new();
    let info = run_into(scn, plant, timing, driver, &mut samples, progress);
    Trace {
        samples,
        step_s: info.step_s,
        control_period_s: info.control_period_s,
    }
}

/// [`run`], handing each sample to `sink` as it is made instead of keeping
/// them.
pub fn run_into(
    scn: &Scenario,
    plant: &PlantParams,
    timing: Timing,
    driver: &mut dyn Driver,
    sink: &mut dyn SampleSink,
    progress: &mut dyn FnMut(f64),
) -> RunInfo {
    let dt = timing.step_s;
    let n_steps = (scn.duration_s / dt).round() as u64;
    let ctrl_every = ((timing.control_period_s / dt).round() as u64).max(1);
    let progress_every = (n_steps / 100).max(1);
    let mut world = World::new(scn.clone(), plant.clone(), dt);
    let mut faults = crate::faults::FaultInjector::new(&scn.faults);
    let mut samples = 0;
    for k in 0..n_steps {
        if k % ctrl_every == 0 {
            let obs = faults.apply(world.observation());
            let cmd = driver.command(&obs);
            world.set_command(cmd, obs.t_s);
        }
        world.step_once();
        for r in world.drain_recorded() {
            sink.sample(&r.sample);
            samples += 1;
        }
        if k % progress_every == 0 {
            progress(k as f64 / n_steps as f64);
        }
    }
    progress(1.0);
    RunInfo {
        step_s: dt,
        control_period_s: ctrl_every as f64 * dt,
        samples,
    }
}
