//! The control stack as a [`Driver`]: optimiser, then cruise controller,
//! combined as the scenario's mode asks.

use crate::runner::{Command, ControlTerms, Driver, Observation};
use crate::scenario::Mode;
use wl_control::cruise::{self, next_reference};
use wl_control::optimizer;
use wl_control::{
    CruiseInput, CruiseParams, CruiseState, MachineFacts, OptimizerParams, OptimizerState,
    SteadyInverse,
};
use wl_model::PlantParams;

/// Optimiser + cruise controller at one period.
pub struct ControlStack {
    mode: Mode,
    opt: OptimizerParams,
    facts: MachineFacts,
    cruise: CruiseParams,
    inverse: SteadyInverse,
    opt_state: OptimizerState,
    cruise_state: CruiseState,
    period_s: f64,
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
            mode,
            opt: opt.clone(),
            facts: MachineFacts::from_plant(plant),
            cruise: cruise.clone(),
            inverse: SteadyInverse::new(plant),
            opt_state: OptimizerState::default(),
            cruise_state: CruiseState::default(),
            period_s,
        }
    }
}

impl Driver for ControlStack {
    fn command(&mut self, obs: &Observation) -> Command {
        let n_mean = obs.motor_speed_rad_s.iter().sum::<f64>() / 4.0;
        let speed = n_mean * self.cruise.wheel_radius_m;
        let reference = next_reference(
            &self.cruise,
            &self.cruise_state,
            obs.setpoint_mps,
            speed,
            self.period_s,
        );
        let (os, oo) = optimizer::step(
            &self.opt,
            &self.facts,
            &self.opt_state,
            reference,
            obs.dp_pa,
            obs.engine_speed_rad_s,
        );
        self.opt_state = os;
        let input = CruiseInput {
            setpoint_mps: obs.setpoint_mps,
            motor_speed_rad_s: n_mean,
            pitch_rad: obs.pitch_rad,
            engine_speed_rad_s: obs.engine_speed_rad_s,
            open_loop_stroke: oo.stroke,
            feedback: matches!(self.mode, Mode::Feedback | Mode::FeedbackFf),
            feed_forward: self.mode == Mode::FeedbackFf,
        };
        let (cs, co) = cruise::step(
            &self.cruise,
            &self.inverse,
            &self.cruise_state,
            &input,
            self.period_s,
        );
        self.cruise_state = cs;
        Command {
            engine_speed_rad_s: oo.engine_speed_rad_s,
            stroke: co.stroke,
            terms: ControlTerms {
                reference_mps: co.reference_mps,
                open_loop_stroke: oo.stroke,
                p: co.p,
                i: co.i,
                d: co.d,
                ff: co.ff,
                region: if input.feedback {
                    co.region as f64
                } else {
                    -1.0
                },
            },
        }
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
    scn.check_mode(mode)?;
    Ok(match (&scn.commands, mode) {
        (Some(cmds), Mode::Fixed) => crate::run(
            scn,
            stack.plant,
            stack.timing,
            &mut crate::runner::FixedDriver(cmds),
            progress,
        ),
        _ => {
            let mut d = ControlStack::new(
                mode,
                stack.plant,
                stack.optimizer,
                stack.cruise,
                stack.timing.control_period_s,
            );
            crate::run(scn, stack.plant, stack.timing, &mut d, progress)
        }
    })
}
