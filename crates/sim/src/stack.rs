//! The control stack as a [`Driver`]: optimiser, then cruise controller,
//! combined as the scenario's mode asks.

use crate::runner::Driver;
use crate::scenario::Mode;
use crate::signals::{Command, GuardedSetpoint, Observation, StackInput};
use crate::split::{CruiseHalf, OptimizerHalf};
use wl_control::guard::SetpointRejected;
use wl_control::{CruiseParams, Faults, GuardParams, OptimizerParams, SetpointGuard};
use wl_model::PlantParams;

/// Optimiser + cruise controller at one period: the two halves the
/// `power_optimizer` and `cruise_controller` nodes run, back to back,
/// behind the setpoint guard each node runs on `/cmd_vel`.
pub struct ControlStack {
    optimizer: OptimizerHalf,
    cruise: CruiseHalf,
    guard: GuardParams,
    setpoint: SetpointGuard,
    wheel_radius_m: f64,
    log: Vec<(f64, Faults)>,
}

impl ControlStack {
    /// A stack for `mode` (which must not be `Fixed`), ticking every `period_s`.
    pub fn new(
        mode: Mode,
        plant: &PlantParams,
        opt: &OptimizerParams,
        cruise: &CruiseParams,
        period_s: f64,
    ) -> Self {
        Self {
            optimizer: OptimizerHalf::new(plant, opt, cruise, period_s),
            cruise: CruiseHalf::new(mode, plant, opt, cruise, period_s),
            guard: cruise.guard.clone(),
            setpoint: SetpointGuard::default(),
            wheel_radius_m: cruise.wheel_radius_m,
            log: Vec::new(),
        }
    }

    /// Every change of the active faults: (time, faults from then on).
    pub fn fault_log(&self) -> &[(f64, Faults)] {
        &self.log
    }

    /// Setpoints rejected so far.
    pub fn setpoints_rejected(&self) -> u64 {
        self.setpoint.rejected()
    }

    /// Gives the look-ahead its map of the route (mode `predictive`).
    pub fn with_map(mut self, terrain: &crate::Terrain) -> Self {
        self.cruise.set_map(terrain.profile());
        self
    }
}

/// What both halves read from `obs`: the setpoint through the setpoint
/// guard (a setpoint is received only when one arrived), the plant values
/// as observed; and why the setpoint was refused, if it was (the guard
/// counts and reports it; a node also logs it). The batch stack and the
/// controller nodes in lockstep (after the same [`crate::FaultInjector`])
/// both read their inputs through it. `wheel_radius_m` turns the measured
/// motor speed into the speed a guard that has heard nothing yet holds.
pub fn guarded_input(
    setpoint: &mut SetpointGuard,
    g: &GuardParams,
    obs: &Observation,
    wheel_radius_m: f64,
) -> (StackInput, Option<SetpointRejected>) {
    let refused = if obs.setpoint.received {
        setpoint.receive(g, obs.setpoint.mps, obs.t_s).err()
    } else {
        None
    };
    let guarded = GuardedSetpoint {
        mps: setpoint.tick(
            g,
            obs.t_s,
            Some(obs.mean_motor_speed_rad_s() * wheel_radius_m),
        ),
    };
    (obs.with_setpoint(guarded), refused)
}

impl Driver for ControlStack {
    fn command(&mut self, obs: &Observation) -> Command {
        let (u, _) = guarded_input(&mut self.setpoint, &self.guard, obs, self.wheel_radius_m);
        let oo = self.optimizer.step(&u);
        let mut c = self.cruise.step(&u, &oo);
        let f = self.setpoint.take_faults().union(c.terms.faults);
        c.terms.faults = f;
        if self.log.last().is_none_or(|l| l.1 != f) {
            self.log.push((obs.t_s, f));
        }
        c
    }
}

/// Everything a run needs besides the scenario.
#[derive(Debug, Clone, Copy)]
pub struct Stack<'a> {
    /// The machine.
    pub plant: &'a PlantParams,
    /// Optimiser settings.
    pub optimizer: &'a OptimizerParams,
    /// Cruise-controller settings.
    pub cruise: &'a CruiseParams,
    /// Plant step and control period.
    pub timing: crate::runner::Timing,
}

/// Runs `scn` in `mode`: the scenario's fixed commands, or the control stack.
/// Fails when the mode cannot drive the scenario ([`crate::Scenario::check_mode`]).
pub fn simulate(
    scn: &crate::Scenario,
    stack: &Stack,
    mode: Mode,
    progress: &mut dyn FnMut(f64),
) -> Result<crate::Trace, crate::ScenarioError> {
    let mut samples = Vec::new();
    let info = simulate_into(scn, stack, mode, &mut samples, progress)?;
    Ok(crate::Trace {
        samples,
        step_s: info.step_s,
        control_period_s: info.control_period_s,
    })
}

/// [`simulate`], streaming each sample into `sink` instead of keeping them.
pub fn simulate_into(
    scn: &crate::Scenario,
    stack: &Stack,
    mode: Mode,
    sink: &mut dyn crate::SampleSink,
    progress: &mut dyn FnMut(f64),
) -> Result<crate::RunInfo, crate::ScenarioError> {
    scn.check_mode(mode)?;
    Ok(match (&scn.commands, mode) {
        (Some(cmds), Mode::Fixed) => crate::runner::run_into(
            scn,
            stack.plant,
            stack.timing,
            &mut crate::runner::FixedDriver(cmds),
            sink,
            progress,
        ),
        _ => {
            let mut d = ControlStack::new(
                mode,
                stack.plant,
                stack.optimizer,
                stack.cruise,
                stack.timing.control_period_s,
            )
            .with_map(&scn.map_terrain);
            crate::runner::run_into(scn, stack.plant, stack.timing, &mut d, sink, progress)
        }
    })
}
