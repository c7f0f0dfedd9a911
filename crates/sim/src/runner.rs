//! The fixed-step batch runner: terrain and profiles in, plant stepped,
//! a driver (fixed commands or the control stack) sampled at its period.

use crate::injector::FaultInjector;
use crate::scenario::{Commands, Scenario};
use crate::signals::{Command, ControlTerms, Observation, Sample};
use crate::world::World;
use serde::Serialize;
use wl_model::PlantParams;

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
            service_brake_nm: 0.0,
            terms: ControlTerms {
                region: -1.0,
                ..ControlTerms::default()
            },
        }
    }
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
    let mut faults = FaultInjector::new(&scn.faults);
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
