//! The control stack cut in two at the node boundary: the optimiser half
//! (`power_optimizer` node) and the cruise-controller half
//! (`cruise_controller` node). [`crate::ControlStack`] is the two run back
//! to back, so the node set and the batch simulator compute the same
//! commands from the same observations (bit for bit, given the same inputs).
//!
//! Both halves shape the speed reference with the same filter from the same
//! inputs (the optimiser needs it for its flow, the controller for its
//! error); started on the same tick they agree exactly.

use crate::scenario::Mode;
use crate::signals::{Command, ControlTerms, StackInput};
use wl_control::cruise::{self, advance_reference_guarded};
use wl_control::guard::GuardInput;
use wl_control::optimizer;
use wl_control::preview::{self, ElevationProfile, LookAhead, PlanLimits, PreviewInput};
use wl_control::{
    CruiseGuard, CruiseInput, CruiseParams, CruiseState, Faults, MachineFacts, OptimizerOutput,
    OptimizerParams, OptimizerState, SteadyInverse,
};
use wl_model::PlantParams;

/// A machine slower than this is at rest for a restarting controller (the
/// batch run and a cold start begin at exactly 0): its reference needs no
/// acceleration taken up.
const MOVING_MPS: f64 = 0.01;

/// When the state comes back after more than the timeout (or at the first
/// tick), both halves restart from the measured state; they apply the same
/// rule to the same stamps, so they restart on the same tick. A state from
/// further back than the timeout is a new timeline (a restarted plant) and
/// counts as a gap too.
fn state_gap(last_fresh_s: Option<f64>, u: &StackInput, timeout_s: f64) -> bool {
    last_fresh_s.is_none_or(|t| (u.t_s - t).abs() > timeout_s)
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
    last_fresh_s: Option<f64>,
    last: OptimizerOutput,
    engine_ramp_rad_s: Option<f64>,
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
            last_fresh_s: None,
            last: OptimizerOutput::default(),
            engine_ramp_rad_s: None,
        }
    }

    /// New optimiser settings from the next tick on; the filter states and
    /// the reference carry over, so the output stays continuous (the
    /// reference filter itself is not changed here: it is the cruise
    /// controller's and both halves must shape the same reference).
    pub fn set_params(&mut self, opt: &OptimizerParams) {
        self.opt = opt.clone();
    }

    /// The cruise controller's new guard settings (its state timeout and
    /// engine rate), from the next tick on; nothing else of it changes.
    pub fn set_guard(&mut self, guard: &wl_control::GuardParams) {
        self.cruise.guard = guard.clone();
    }

    /// One tick. A stale state holds the last output; a state back after a
    /// gap (or the first) restarts the reference at the measured speed and
    /// the filters at the measured pressure, and the engine-speed command
    /// at the measured engine speed, from where it moves to the optimiser's
    /// at the engine's rate limit (bumpless).
    pub fn step(&mut self, u: &StackInput) -> OptimizerOutput {
        if !u.state_fresh {
            return self.last;
        }
        if state_gap(self.last_fresh_s, u, self.cruise.guard.state_timeout_s) {
            self.reference = CruiseState::default();
            self.state = OptimizerState::settled(&self.opt, u.dp_pa);
            // From the command in force if this half gave one, else (a
            // restarted node) from the measured engine speed.
            self.engine_ramp_rad_s = Some(if self.last_fresh_s.is_some() {
                self.last.engine_speed_rad_s
            } else {
                u.engine_speed_rad_s
            });
        }
        self.last_fresh_s = Some(u.t_s);
        let speed = u.mean_motor_speed_rad_s() * self.cruise.wheel_radius_m;
        self.reference = advance_reference_guarded(
            &self.cruise,
            &self.reference,
            u.setpoint.mps,
            speed,
            u.engine_speed_rad_s,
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
        let mut out = out;
        if let Some(e) = self.engine_ramp_rad_s {
            let step = self.cruise.guard.engine_rate_limit_rad_s2 * self.period_s;
            let next = e + (out.engine_speed_rad_s - e).clamp(-step, step);
            self.engine_ramp_rad_s = (next != out.engine_speed_rad_s).then_some(next);
            out.engine_speed_rad_s = next;
        }
        self.last = out;
        out
    }
}

/// The cruise-controller half: the optimiser's output and the plant's
/// state in, the actuator command out.
#[derive(Debug, Clone)]
pub struct CruiseHalf {
    mode: Mode,
    cruise: CruiseParams,
    limits: PlanLimits,
    inverse: SteadyInverse,
    state: CruiseState,
    map: Option<ElevationProfile>,
    last_look: LookAhead,
    capacitance_m3_pa: f64,
    motor_displacement_m3_per_rad: f64,
    period_s: f64,
    guard: CruiseGuard,
    brake_state: wl_control::BrakeState,
    last: Option<Command>,
    faults: Faults,
    resuming: bool,
    /// The tick after a restart on a moving machine: the reference takes up
    /// the measured acceleration (see [`CruiseHalf::step`]).
    reseat: bool,
    /// The last tick's inputs, replayed (stale) by [`CruiseHalf::step_without_state`].
    last_input: Option<(StackInput, OptimizerOutput)>,
    /// The time of the last state the controller ran on.
    last_run_s: Option<f64>,
}

impl CruiseHalf {
    /// The controller in `mode` (not `Fixed`) ticking every `period_s`;
    /// `opt` gives the stroke cap and torque reserve the look-ahead plans with.
    pub fn new(
        mode: Mode,
        plant: &PlantParams,
        opt: &OptimizerParams,
        cruise: &CruiseParams,
        period_s: f64,
    ) -> Self {
        Self {
            mode,
            cruise: cruise.clone(),
            limits: PlanLimits {
                stroke_max: opt.stroke_max,
                power_reserve: opt.power_reserve,
            },
            inverse: SteadyInverse::new(plant),
            state: CruiseState::default(),
            map: None,
            last_look: LookAhead::default(),
            capacitance_m3_pa: plant.circuit.line_capacitance_m3_pa(),
            motor_displacement_m3_per_rad: plant.motor.displacement_m3_per_rad,
            period_s,
            guard: CruiseGuard::default(),
            brake_state: wl_control::BrakeState::default(),
            last: None,
            faults: Faults::default(),
            resuming: false,
            reseat: false,
            last_input: None,
            last_run_s: None,
        }
    }

    /// A control period at `t_s` in which no plant state arrived (the
    /// node's watchdog; the plant's clock may have stopped with it): the
    /// last tick's inputs are taken again as stale, exactly as the batch
    /// simulator's `state_loss` fault replays the last state, so the guard
    /// holds the stroke, then ramps it to the safe stroke once the state is
    /// `state_timeout_s` old. `None` before the first tick: no command of
    /// this controller is in force, so there is nothing to hold.
    pub fn step_without_state(&mut self, t_s: f64) -> Option<Command> {
        let (mut u, opt) = self.last_input?;
        u.t_s = t_s;
        u.state_fresh = false;
        Some(self.step(&u, &opt))
    }

    /// Faults the guard saw at the last tick.
    pub fn faults(&self) -> Faults {
        self.faults
    }

    /// The map of the route ahead the look-ahead reads (mode `predictive`).
    pub fn set_map(&mut self, map: Option<ElevationProfile>) {
        self.map = map;
    }

    /// The map in use.
    pub fn map(&self) -> Option<&ElevationProfile> {
        self.map.as_ref()
    }

    /// What the look-ahead asked for at the last tick.
    pub fn look_ahead(&self) -> LookAhead {
        self.last_look
    }

    /// The mode it runs in.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// New gains, limits, bands or feed-forward from the next tick on,
    /// applied bumplessly: the integrator takes up the change of the P and D
    /// terms, so the feedback stroke does not jump.
    pub fn set_params(&mut self, cruise: &CruiseParams) {
        self.cruise = cruise.clone();
        self.state.retuned = true;
    }

    /// One tick, supervised by [`CruiseGuard`]: a lost state ramps the
    /// stroke to the safe stroke; the state's return (and the first tick)
    /// restarts the controller bumpless from the stroke in force; a stale
    /// IMU fades the feed-forward; engine droop caps the stroke.
    pub fn step(&mut self, u: &StackInput, opt: &OptimizerOutput) -> Command {
        self.last_input = Some((*u, *opt));
        let g = &self.cruise.guard;
        let in_force = self.last.map_or(u.stroke, |c| c.stroke);
        let d = self.guard.tick(
            g,
            &GuardInput {
                now_s: u.t_s,
                imu_age_s: u.imu_age_s,
                state_fresh: u.state_fresh,
                engine_speed_rad_s: u.engine_speed_rad_s,
                engine_cmd_rad_s: opt.engine_speed_rad_s,
                dp_pa: u.dp_pa,
            },
            in_force,
        );
        self.faults = d.faults;
        if let Some(stroke) = d.hold_stroke {
            let mut c = self.last.unwrap_or(Command {
                engine_speed_rad_s: opt.engine_speed_rad_s,
                stroke,
                service_brake_nm: 0.0,
                terms: ControlTerms::default(),
            });
            c.stroke = stroke;
            c.terms.faults = d.faults;
            self.last = Some(c);
            return c;
        }
        let speed_mps = u.mean_motor_speed_rad_s() * self.cruise.wheel_radius_m;
        let reseat = std::mem::take(&mut self.reseat) && !d.restart;
        if reseat {
            // A restarted reference starts at the machine's speed but at
            // rest; on a machine that brakes or accelerates (a respawned
            // controller taking over from one whose deadman had tripped)
            // the rate of error that leaves, through Table 4's Kd, stepped
            // the stroke by 0.09-0.15 a tick in the first 50 ms. The second
            // tick knows the acceleration: the reference takes it up, the
            // derivative starts again and the integrator is set below, as at
            // the restart, so the error and its rate are zero.
            let accel = (speed_mps - self.state.last_speed_mps) / self.period_s;
            let r = cruise::restarted_reference(u.setpoint.mps, speed_mps, accel);
            self.state.reference_mps = r.reference_mps;
            self.state.reference_accel_mps2 = r.reference_accel_mps2;
            self.state.derivative = 0.0;
        }
        if d.restart {
            // After a loss the stroke also moves from the one in force at
            // the safe-stroke rate, where the feedback's authority cannot
            // bridge the gap to the restarted controller's.
            self.resuming = self.last.is_some();
            // On a moving machine the next tick, with two states, gives its
            // acceleration, and the reference takes it up.
            self.reseat = speed_mps.abs() > MOVING_MPS;
            self.state = CruiseState::bumpless(&self.cruise, speed_mps, opt.stroke, in_force);
            // The reference restarts at the measured speed, as the optimiser's does.
            self.state.started = false;
        }
        let predictive =
            self.mode == Mode::Predictive && self.map.is_some() && u.distance_m.is_finite();
        let look = match (&self.map, predictive) {
            (Some(map), true) => preview::plan(
                &self.cruise.preview,
                &self.limits,
                &self.inverse,
                map,
                &PreviewInput {
                    distance_m: u.distance_m,
                    speed_mps: self.state.reference_mps,
                    pitch_rad: u.pitch_rad,
                    engine_speed_rad_s: u.engine_speed_rad_s,
                },
            ),
            _ => LookAhead {
                ff_pitch_rad: u.pitch_rad,
                ..LookAhead::default()
            },
        };
        self.last_look = look;
        // The look-ahead also knows the tractive force the grade takes, so
        // it tracks speed over ground: wheel speed less the tire slip the
        // model expects at the nominal friction (1 % on 10°).
        // Backwards is the mirror image (a grade uphill forwards is downhill
        // in reverse).
        let mu = self.cruise.preview.nominal_friction;
        let dir = if self.state.reference_mps < 0.0 {
            -1.0
        } else {
            1.0
        };
        let (slip_now, slip_ahead) = if predictive {
            (
                self.inverse.slip_factor(dir * u.pitch_rad, mu),
                self.inverse.slip_factor(dir * look.ff_pitch_rad, mu),
            )
        } else {
            (1.0, 1.0)
        };
        let input = CruiseInput {
            setpoint_mps: u.setpoint.mps,
            motor_speed_rad_s: u.mean_motor_speed_rad_s() / slip_now,
            pitch_rad: look.ff_pitch_rad,
            engine_speed_rad_s: u.engine_speed_rad_s,
            open_loop_stroke: opt.stroke,
            feedback: matches!(
                self.mode,
                Mode::Feedback | Mode::FeedbackFf | Mode::Predictive
            ),
            feed_forward: matches!(self.mode, Mode::FeedbackFf | Mode::Predictive),
            ff_weight: d.ff_weight,
            // The look-ahead feeds forward the whole open-loop stroke the
            // model needs on the previewed pitch, less what the optimiser
            // gives: the optimiser's constant efficiencies already follow
            // the pressure, so adding the grade's stroke on top would count
            // the leakage twice (the feedback then winds against it).
            feed_forward_stroke: predictive.then(|| {
                let steady = self.inverse.steady_stroke(
                    self.state.reference_mps * slip_ahead,
                    u.engine_speed_rad_s,
                    look.ff_pitch_rad,
                );
                // Compressing the line for the coming pressure rise takes
                // flow beyond the motors' (6 % during a 10° ramp-in): the
                // same stroke per flow, linearised about the steady point.
                let v = (self.state.reference_mps * slip_ahead).abs();
                let q_motors =
                    4.0 * self.motor_displacement_m3_per_rad * v / self.cruise.wheel_radius_m;
                let q_compress =
                    self.capacitance_m3_pa * (dir * look.ff_pressure_rate_pa_s).max(0.0);
                let compress = if q_motors > 0.0 {
                    steady * q_compress / q_motors
                } else {
                    0.0
                };
                steady + compress - opt.stroke
            }),
        };
        if (d.restart || reseat) && input.feedback {
            // Bumpless: the integrator takes what the first command's P, D
            // and feed-forward leave to reach the stroke in force (as far as
            // the feedback authority reaches), found by a trial tick.
            let (_, probe) = cruise::step(
                &self.cruise,
                &self.inverse,
                &self.state,
                &input,
                self.period_s,
            );
            let a = self.cruise.feedback_authority;
            let i = (in_force - opt.stroke - probe.ff - probe.p - probe.d).clamp(-a, a);
            self.state.integral = i;
            self.state.last_feedback = probe.p + i + probe.d;
        }
        // After stale ticks (a lost state: the stroke held) the speed has
        // changed over several periods; the derivative takes it per period,
        // not all in one tick (it kicked the stroke by Kd times the lost
        // periods' acceleration).
        let periods = self
            .last_run_s
            .filter(|_| !d.restart)
            .map_or(1.0, |t| ((u.t_s - t) / self.period_s).round().max(1.0));
        if periods > 1.0 {
            let v = u.mean_motor_speed_rad_s() / slip_now * self.cruise.wheel_radius_m;
            self.state.last_speed_mps = v - (v - self.state.last_speed_mps) / periods;
        }
        self.last_run_s = Some(u.t_s);
        let prev_speed_mps = self.state.last_speed_mps;
        let (s, co) = cruise::step(
            &self.cruise,
            &self.inverse,
            &self.state,
            &input,
            self.period_s,
        );
        self.state = s;
        let mut stroke = co
            .stroke
            .clamp(-d.stroke_cap, d.stroke_cap)
            .clamp(self.cruise.stroke_min, self.cruise.stroke_max);
        if self.resuming {
            let step = self.cruise.guard.safe_stroke_rate_per_s * self.period_s;
            let limited = in_force + (stroke - in_force).clamp(-step, step);
            self.resuming = limited != stroke;
            if self.resuming {
                // Tracking while the limit holds: the controller follows
                // the stroke it gets instead of winding up against a limit
                // it does not know of. Its reference is put back on the
                // machine (speed and acceleration, so the error and its
                // rate are zero) and the integrator takes what the limited
                // stroke leaves (as far as the authority reaches). Without
                // it the reference ran away from a machine the limit held
                // back, P and I wound up, and the limit's release let the
                // wound-up output fall 0.056 in a tick (tests/safety.rs).
                let accel = (speed_mps - prev_speed_mps) / self.period_s;
                let r = cruise::restarted_reference(u.setpoint.mps, speed_mps, accel);
                self.state.reference_mps = r.reference_mps;
                self.state.reference_accel_mps2 = r.reference_accel_mps2;
                self.state.derivative = 0.0;
                let a = self.cruise.feedback_authority;
                let fb = (limited - opt.stroke - co.ff).clamp(-a, a);
                self.state.integral = fb;
                self.state.last_feedback = fb;
            }
            stroke = limited;
        }
        let (brake_state, service_brake_nm) = wl_control::brake::step(
            &self.cruise.service_brake,
            &self.brake_state,
            &wl_control::brake::BrakeInput {
                engine_speed_rad_s: u.engine_speed_rad_s,
                dp_pa: u.dp_pa,
                speed_mps,
            },
            self.period_s,
        );
        self.brake_state = brake_state;
        let c = Command {
            engine_speed_rad_s: opt.engine_speed_rad_s.max(look.engine_speed_rad_s),
            stroke,
            service_brake_nm,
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
                faults: d.faults,
            },
        };
        self.last = Some(c);
        c
    }
}
