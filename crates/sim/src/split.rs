//! The control stack cut in two at the node boundary: the optimiser half
//! (`power_optimizer` node) and the cruise-controller half
//! (`cruise_controller` node). [`crate::ControlStack`] is the two run back
//! to back, so the node set and the batch simulator compute the same
//! commands from the same observations (bit for bit, given the same inputs).
//!
//! Both halves shape the speed reference with the same filter from the same
//! inputs (the optimiser needs it for its flow, the controller for its
//! error); started on the same tick they agree exactly.

use crate::runner::{Command, ControlTerms};
use crate::scenario::Mode;
use wl_control::cruise::{self, advance_reference};
use wl_control::optimizer;
use wl_control::{
    CruiseInput, CruiseParams, CruiseState, MachineFacts, OptimizerOutput, OptimizerParams,
    OptimizerState, SteadyInverse,
};
use wl_model::PlantParams;

/// What both halves read from the plant at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StackInput {
    /// Operator's speed setpoint.
    pub setpoint_mps: f64,
    /// Wheel-motor speeds.
    pub motor_speed_rad_s: [f64; 4],
    /// Engine speed.
    pub engine_speed_rad_s: f64,
    /// Differential pressure.
    pub dp_pa: f64,
    /// Measured pitch.
    pub pitch_rad: f64,
}

impl StackInput {
    /// Mean wheel-motor speed, the scheduling and feedback variable.
    pub fn mean_motor_speed_rad_s(&self) -> f64 {
        self.motor_speed_rad_s.iter().sum::<f64>() / 4.0
    }
}

/// The optimiser half: shaped reference in, open-loop stroke and engine speed out.
#[derive(Debug, Clone)]
pub struct OptimizerHalf {
    opt: OptimizerParams,
    facts: MachineFacts,
    cruise: CruiseParams,
    reference: CruiseState,
    state: OptimizerState,
    period_s: f64,
}

impl OptimizerHalf {
    /// The optimiser ticking every `period_s`; `cruise` gives the reference filter.
    pub fn new(
        plant: &PlantParams,
        opt: &OptimizerParams,
        cruise: &CruiseParams,
        period_s: f64,
    ) -> Self {
        Self {
            opt: opt.clone(),
            facts: MachineFacts::from_plant(plant),
            cruise: cruise.clone(),
            reference: CruiseState::default(),
            state: OptimizerState::default(),
            period_s,
        }
    }

    /// One tick.
    pub fn step(&mut self, u: &StackInput) -> OptimizerOutput {
        let speed = u.mean_motor_speed_rad_s() * self.cruise.wheel_radius_m;
        self.reference = advance_reference(
            &self.cruise,
            &self.reference,
            u.setpoint_mps,
            speed,
            self.period_s,
        );
        let reference = self.reference.reference_mps;
        let (s, out) = optimizer::step(
            &self.opt,
            &self.facts,
            &self.state,
            reference,
            u.dp_pa,
            u.engine_speed_rad_s,
        );
        self.state = s;
        out
    }
}

/// The cruise-controller half: the optimiser's output and the plant's
/// state in, the actuator command out.
#[derive(Debug, Clone)]
pub struct CruiseHalf {
    mode: Mode,
    cruise: CruiseParams,
    inverse: SteadyInverse,
    state: CruiseState,
    period_s: f64,
}

impl CruiseHalf {
    /// The controller in `mode` (not `Fixed`) ticking every `period_s`.
    pub fn new(mode: Mode, plant: &PlantParams, cruise: &CruiseParams, period_s: f64) -> Self {
        Self {
            mode,
            cruise: cruise.clone(),
            inverse: SteadyInverse::new(plant),
            state: CruiseState::default(),
            period_s,
        }
    }

    /// The mode it runs in.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// One tick.
    pub fn step(&mut self, u: &StackInput, opt: &OptimizerOutput) -> Command {
        let input = CruiseInput {
            setpoint_mps: u.setpoint_mps,
            motor_speed_rad_s: u.mean_motor_speed_rad_s(),
            pitch_rad: u.pitch_rad,
            engine_speed_rad_s: u.engine_speed_rad_s,
            open_loop_stroke: opt.stroke,
            feedback: matches!(self.mode, Mode::Feedback | Mode::FeedbackFf),
            feed_forward: self.mode == Mode::FeedbackFf,
        };
        let (s, co) = cruise::step(
            &self.cruise,
            &self.inverse,
            &self.state,
            &input,
            self.period_s,
        );
        self.state = s;
        Command {
            engine_speed_rad_s: opt.engine_speed_rad_s,
            stroke: co.stroke,
            terms: ControlTerms {
                reference_mps: co.reference_mps,
                open_loop_stroke: opt.stroke,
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
