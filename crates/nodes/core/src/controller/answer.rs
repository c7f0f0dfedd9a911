//! The answers: each optimiser command, in order, stepped with the state
//! it answers (matched by stamp) and, in lockstep, that state's pitch and
//! the operator's setpoint for it; then sent as command and terms.

use super::{ControllerCore, ControllerMsg};
use crate::{DriveCommand, LockstepSetpoint, Stamp};
use std::time::Duration;
use wl_sim::sample_codec::encode_terms;
use wl_sim::Command;

impl ControllerCore {
    pub(super) fn send(&mut self, stamp: Stamp, t_s: f64, cmd: Command) {
        self.out
            .publish(ControllerMsg::Terms(encode_terms(t_s, &cmd.terms)));
        self.out.publish(ControllerMsg::Command(DriveCommand {
            stamp,
            stroke: cmd.stroke,
            engine_speed_rad_s: cmd.engine_speed_rad_s,
            service_brake_nm: cmd.service_brake_nm,
        }));
        self.last = Some((t_s, cmd));
    }

    /// After every event: the report if due, then the answers to the
    /// optimiser's commands, in order, each with the state it answers (and,
    /// in lockstep, that state's pitch) once they are here.
    pub(super) fn settle(&mut self, now: Duration) {
        if std::mem::take(&mut self.report_due) {
            let d = self.diagnostic();
            self.out.diagnostic(d);
        }
        let wait = Duration::from_secs_f64(super::STATE_WAIT_PERIODS * self.run.period_s());
        while let Some(&(oc, came)) = self.pending.front() {
            let lockstep = self.run.lockstep;
            let js = self.states.iter().rev().find(|j| j.stamp == oc.stamp);
            let pitch = if lockstep {
                self.grades
                    .iter()
                    .rev()
                    .find(|g| g.0 == oc.stamp)
                    .map(|g| g.1)
            } else {
                Some(self.grade_rad)
            };
            let (js, pitch, own) = match (js, pitch) {
                (Some(j), Some(p)) => (*j, p, true),
                // Lockstep waits for the state and its pitch; on the wall
                // clock the state a little while (a loaded host may bring
                // it after the optimiser's answer to it: answered with an
                // older state, the controller saw several periods of speed
                // change in one tick and the derivative kicked the stroke),
                // unless a later state is here (the plant's states come in
                // order: this one was lost); then the newest state before
                // it stands in for a lost one (a later one would bring
                // several periods of speed change into one tick).
                _ if lockstep => break,
                (None, _)
                    if now.saturating_sub(came) < wait
                        && !self.states.iter().any(|j| j.stamp.0 > oc.stamp.0) =>
                {
                    break
                }
                (None, _) => {
                    self.unmatched += 1;
                    // Not across timelines (a restarted plant's, or one
                    // this node has not taken yet).
                    match self
                        .states
                        .iter()
                        .rev()
                        .find(|j| j.stamp.0 < oc.stamp.0)
                        .or(self.states.back())
                        .filter(|j| (j.stamp.secs() - oc.stamp.secs()).abs() <= 1.0)
                    {
                        Some(j) => (*j, self.grade_rad, false),
                        None => {
                            self.pending.pop_front();
                            continue;
                        }
                    }
                }
                (Some(j), None) => (*j, self.grade_rad, true),
            };
            let operator = self.operator.for_state(&self.run, js.stamp);
            if operator == LockstepSetpoint::Wait {
                break;
            }
            self.pending.pop_front();
            let Some(mut u) = js.input else {
                self.bad += 1;
                let msg = "/joint_states refused: a joint is missing, its arrays disagree or a value is not finite";
                self.out.warn_limited(&mut self.warn_input, now, msg);
                continue;
            };
            u.pitch_rad = pitch;
            // A stand-in is not this command's state: taken as stale, as
            // the batch runner's lost state, so the stroke is held for the
            // tick (computed from another state, the derivative saw the
            // wrong number of periods of speed change).
            u.state_fresh &= own;
            // The plant's own count of its time (the stamp loses the last bits).
            u.t_s = self.run.state_time_s(js.stamp);
            u.imu_age_s = if lockstep {
                0.0
            } else {
                self.imu_at_s
                    .map_or(f64::INFINITY, |a| (js.stamp.secs() - a).max(0.0))
            };
            if self.odometer.started() {
                u.distance_m = self.odometer.distance_m();
            }
            // In lockstep: the operator's setpoint and the scenario's
            // faults, read at the state's time as the batch runner reads
            // them (a lost state is the last one again, marked stale; the
            // answer still carries the fresh stamp, so the plant steps on).
            let u = self.operator.input(u, operator, &mut self.out, now);
            let opt = wl_control::OptimizerOutput {
                stroke: oc.stroke,
                engine_speed_rad_s: oc.engine_speed_rad_s,
                ..Default::default()
            };
            let mut cmd = self.half.step(&u, &opt);
            cmd.terms.faults = cmd.terms.faults.union(self.operator.setpoint.take_faults());
            self.seen = self.seen.union(cmd.terms.faults);
            self.ticks += 1;
            if let Some((at, t_tick)) = self.last_answer.filter(|_| self.blind) {
                self.blind = false;
                self.out.warn(format!(
                    "state back after {:.2} s without one: resuming bumpless from the stroke in force ({:.3} -> {:.3})",
                    now.saturating_sub(at).as_secs_f64().max(u.t_s - t_tick),
                    self.last.as_ref().map_or(cmd.stroke, |l| l.1.stroke),
                    cmd.stroke
                ));
            }
            self.ended = false;
            self.last_answer = Some((now, u.t_s));
            self.send(oc.stamp, oc.stamp.secs(), cmd);
        }
    }
}
