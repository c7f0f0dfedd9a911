//! What every core knows of the run (parameters, scenario, lockstep), and
//! the lockstep helpers: the plant's time of a stamp, the operator's
//! setpoint for a state, the replay's `/cmd_vel` paired with its state.

use crate::{Stamp, Throttle, Twist};
use std::collections::BTreeMap;
use wl_params::{LockstepOperator, MachineConfig};
use wl_sim::{Mode, Scenario};

/// The run a node core is part of: every node's parameters, the scenario,
/// and the node's own lockstep settings.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// Every node's parameters.
    pub config: MachineConfig,
    /// The scenario, or level ground driven by `/cmd_vel`.
    pub scenario: Scenario,
    /// Whether a scenario file was given (the run then ends at its duration).
    pub scripted: bool,
    /// The controller's mode.
    pub mode: Mode,
    /// In lockstep with the plant (no wall clock).
    pub lockstep: bool,
    /// The operator in lockstep.
    pub lockstep_operator: LockstepOperator,
}

impl RunConfig {
    /// The control period of the node set (the controller's).
    pub fn period_s(&self) -> f64 {
        self.config.cruise.period_s
    }

    /// The state time of a stamp (seconds), rebuilt exactly as the plant's
    /// world counts it (`steps × step`), so a controller evaluates the
    /// scenario's setpoint at the very time the batch simulator does.
    pub fn state_time_s(&self, stamp: Stamp) -> f64 {
        let dt = self.config.plant.step_s;
        (stamp.secs() / dt).round() * dt
    }

    /// In lockstep with the scenario as the operator (`lockstep_operator:
    /// scenario`): `/cmd_vel` is then ignored by the controllers, as the
    /// batch runner has no other operator (a stray message would otherwise
    /// count as a fresh setpoint during an injected `setpoint_loss`).
    pub fn scenario_operates(&self) -> bool {
        self.lockstep && self.scripted && self.lockstep_operator == LockstepOperator::Scenario
    }

    /// The operator's setpoint for the state stamped `stamp` in lockstep:
    /// the scenario's profile read at the state's time, as the batch
    /// simulator reads it, or the replay's message for the state (`paired`).
    pub fn lockstep_setpoint(
        &self,
        paired: Option<&mut PairedOperator>,
        stamp: Stamp,
    ) -> LockstepSetpoint {
        match paired {
            Some(p) => p.for_state(stamp).map_or(LockstepSetpoint::Wait, |tw| {
                LockstepSetpoint::Value(tw.speed_mps)
            }),
            None if self.scenario_operates() => {
                LockstepSetpoint::Value(self.scenario.setpoint_mps.at(self.state_time_s(stamp)))
            }
            None => LockstepSetpoint::Free,
        }
    }

    /// In lockstep with `lockstep_operator: cmd_vel`, the `/cmd_vel`
    /// messages are paired with the states by their source timestamps;
    /// otherwise `None` (each message counts when it arrives).
    pub fn paired_operator(&self) -> Option<PairedOperator> {
        (self.lockstep && self.lockstep_operator == LockstepOperator::CmdVel)
            .then(|| PairedOperator::new(self.period_s()))
    }

    /// The scenario's end, or never without one.
    pub fn duration_s(&self) -> f64 {
        if self.scripted {
            self.scenario.duration_s
        } else {
            f64::INFINITY
        }
    }

    /// Whether the state stamped `stamp` is the scenario's last (the plant
    /// publishes none after it: the run ended, nothing was lost).
    pub fn is_last_state(&self, stamp: Stamp) -> bool {
        self.scripted && self.state_time_s(stamp) >= self.scenario.duration_s - 1e-9
    }
}

/// The operator's setpoint for a state, as [`RunConfig::lockstep_setpoint`] finds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LockstepSetpoint {
    /// Not in lockstep: each `/cmd_vel` counts when it arrives.
    Free,
    /// This one, received at the state's time.
    Value(f64),
    /// The replay's message for the state has not come yet.
    Wait,
}

/// The operator's messages of a lockstep replay, each for the state its DDS
/// source timestamp names (the player sets it to the state's simulated
/// time: a Twist has no stamp). A message sent again (the player repeats
/// while the plant waits, to make up for a lost one) replaces its twin.
/// Messages and states meet on the control tick, an integer.
#[derive(Debug, Clone)]
pub struct PairedOperator {
    period_ns: i64,
    by_tick: BTreeMap<i64, Twist>,
    untagged: u64,
}

impl PairedOperator {
    /// Empty, for states every `period_s`.
    pub fn new(period_s: f64) -> Self {
        Self {
            period_ns: Stamp::from_secs(period_s).0.max(1),
            by_tick: BTreeMap::new(),
            untagged: 0,
        }
    }

    /// The control tick nearest to `stamp`.
    fn tick(&self, stamp: Stamp) -> i64 {
        stamp
            .0
            .saturating_add(self.period_ns / 2)
            .div_euclid(self.period_ns)
            .max(0)
    }

    /// A message and its source timestamp; one without cannot be placed
    /// and is counted and dropped.
    pub fn push(&mut self, m: Twist, source: Option<Stamp>) {
        match source {
            Some(s) => {
                let k = self.tick(s);
                self.by_tick.insert(k, m);
            }
            None => self.untagged += 1,
        }
    }

    /// Messages dropped for want of a source timestamp.
    pub fn untagged(&self) -> u64 {
        self.untagged
    }

    /// The message for the state stamped `stamp`, once it has arrived;
    /// older ones are dropped (states come in order).
    pub fn for_state(&mut self, stamp: Stamp) -> Option<Twist> {
        let k = self.tick(stamp);
        self.by_tick = self.by_tick.split_off(&k);
        self.by_tick.get(&k).copied()
    }
}

/// The stack input a controller core takes for the state `u` (its time
/// already the plant's): in lockstep the operator's setpoint through the
/// scenario's faults ([`lockstep_input`]; a refused setpoint returned as
/// the warning to write), otherwise the setpoint guard's standing setpoint.
pub fn operator_input(
    u: wl_sim::PlantReading,
    operator: LockstepSetpoint,
    faults: &mut wl_sim::FaultInjector,
    setpoint: &mut wl_control::SetpointGuard,
    g: &wl_control::GuardParams,
    wheel_radius_m: f64,
) -> (wl_sim::StackInput, Option<String>) {
    match operator {
        LockstepSetpoint::Value(sp) => {
            let (u, refused) = lockstep_input(&u, sp, faults, setpoint, g, wheel_radius_m);
            (
                u,
                refused.map(|e| format!("lockstep setpoint refused: {e}")),
            )
        }
        _ => (
            u.with_setpoint(wl_sim::GuardedSetpoint {
                mps: setpoint.tick(g, u.t_s, Some(u.mean_motor_speed_rad_s() * wheel_radius_m)),
            }),
            None,
        ),
    }
}

/// What a controller core reads in lockstep of the state `u` (its time
/// already the plant's) with the operator's setpoint `setpoint_mps`: the
/// observation passed through the scenario's fault windows by `faults`, as
/// the batch runner passes its observations, then read through the setpoint
/// guard with `wl_sim::guarded_input`; and why the setpoint was refused, if
/// it was. A lost state is the last one again, marked stale: the node still
/// answers the fresh state's stamp, so the plant's handshake goes on.
pub fn lockstep_input(
    u: &wl_sim::PlantReading,
    setpoint_mps: f64,
    faults: &mut wl_sim::FaultInjector,
    setpoint: &mut wl_control::SetpointGuard,
    g: &wl_control::GuardParams,
    wheel_radius_m: f64,
) -> (
    wl_sim::StackInput,
    Option<wl_control::guard::SetpointRejected>,
) {
    let obs = faults.apply(u.with_setpoint(wl_sim::OfferedSetpoint {
        mps: setpoint_mps,
        received: true,
    }));
    wl_sim::guarded_input(setpoint, g, &obs, wheel_radius_m)
}

/// The operator's side of a controller core (both halves have one): the
/// setpoint guard on the guard settings in force, the lockstep replay's
/// paired `/cmd_vel`, the scenario's fault windows, and the rate limit of
/// refusal warnings.
#[derive(Debug, Clone)]
pub struct Operator {
    /// The guard settings in force.
    pub guard: wl_control::GuardParams,
    /// The setpoint guard.
    pub setpoint: wl_control::SetpointGuard,
    paired: Option<PairedOperator>,
    injector: wl_sim::FaultInjector,
    warn: Throttle,
    wheel_radius_m: f64,
    /// The plant time of the last state read; `None` before the first.
    clock_s: Option<f64>,
}

impl Operator {
    /// For the run `run`, on the controller's guard settings.
    pub fn new(run: &RunConfig) -> Self {
        Self {
            guard: run.config.cruise.params.guard.clone(),
            setpoint: wl_control::SetpointGuard::default(),
            paired: run.paired_operator(),
            injector: wl_sim::FaultInjector::new(&run.scenario.faults),
            warn: Throttle::per_second(),
            wheel_radius_m: run.config.cruise.params.wheel_radius_m,
            clock_s: None,
        }
    }

    /// A `/cmd_vel` at the plant's time `t_s` (a replay's is kept for its
    /// state; with the scenario as the operator it is ignored).
    pub fn on_cmd_vel<M>(
        &mut self,
        run: &RunConfig,
        out: &mut crate::Outbox<M>,
        now: std::time::Duration,
        tw: Twist,
        source_stamp: Option<Stamp>,
        t_s: f64,
    ) {
        match self.paired.as_mut() {
            Some(p) => p.push(tw, source_stamp),
            // In lockstep the scenario is the only operator.
            None if run.scenario_operates() => {}
            None => {
                if let Err(e) = self.setpoint.receive(&self.guard, tw.speed_mps, t_s) {
                    let msg = format!("/cmd_vel refused: {e}; the last valid setpoint stands");
                    out.warn_limited(&mut self.warn, now, &msg);
                }
            }
        }
    }

    /// New guard settings, at once and bumplessly.
    pub fn retune(&mut self, g: &wl_control::GuardParams) {
        self.guard = g.clone();
        self.setpoint.retune(g);
    }

    /// The operator's setpoint for the state stamped `stamp` ([`RunConfig::lockstep_setpoint`]).
    pub fn for_state(&mut self, run: &RunConfig, stamp: Stamp) -> LockstepSetpoint {
        run.lockstep_setpoint(self.paired.as_mut(), stamp)
    }

    /// The stack input for the state `u` ([`operator_input`]), a refusal
    /// warned through `out`.
    pub fn input<M>(
        &mut self,
        u: wl_sim::PlantReading,
        operator: LockstepSetpoint,
        out: &mut crate::Outbox<M>,
        now: std::time::Duration,
    ) -> wl_sim::StackInput {
        // A first state, or a restarted plant's (its clock a second or more
        // behind): the setpoint heard so far is heard on this clock.
        if self.clock_s.is_none_or(|c| u.t_s < c - 1.0) {
            self.setpoint.rebase(u.t_s);
        }
        self.clock_s = Some(u.t_s);
        let (u, refused) = operator_input(
            u,
            operator,
            &mut self.injector,
            &mut self.setpoint,
            &self.guard,
            self.wheel_radius_m,
        );
        if let Some(e) = refused {
            out.warn_limited(&mut self.warn, now, &e);
        }
        u
    }

    /// The standing setpoint at the plant's time `t_s`.
    pub fn setpoint_mps(&mut self, t_s: f64) -> f64 {
        self.setpoint.tick(&self.guard, t_s, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tw(v: f64) -> Twist {
        Twist {
            speed_mps: v,
            yaw_rate_rad_s: 0.0,
        }
    }

    #[test]
    fn messages_pair_with_the_state_their_source_timestamp_names() {
        let mut p = PairedOperator::new(0.01);
        // Out of order, one sent twice, one a nanosecond short (as RTPS
        // fractions convert), one without a timestamp.
        p.push(tw(2.0), Some(Stamp(20_000_000)));
        p.push(tw(1.0), Some(Stamp(9_999_999)));
        p.push(tw(1.0), Some(Stamp(10_000_000)));
        p.push(tw(9.0), None);
        assert_eq!(p.untagged(), 1);
        let s = Stamp::from_secs;
        assert_eq!(p.for_state(s(0.0)), None, "nothing for tick 0 yet");
        assert_eq!(p.for_state(s(0.01)).map(|t| t.speed_mps), Some(1.0));
        assert_eq!(p.for_state(s(0.02)).map(|t| t.speed_mps), Some(2.0));
        // Older ones are gone once a later state asked.
        p.push(tw(5.0), Some(Stamp(30_000_000)));
        assert_eq!(p.for_state(s(0.03)).map(|t| t.speed_mps), Some(5.0));
        assert_eq!(p.for_state(s(0.01)), None);
    }
}
