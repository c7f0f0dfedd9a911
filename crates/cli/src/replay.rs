//! Replaying a recorded `/cmd_vel` (`--cmd-vel-bag BAG`): the bag's
//! operator messages put on the simulated timeline, one per control period,
//! for `simulate` (as the scenario's setpoint profile) and for
//! `launch --lockstep` (published on `/cmd_vel`, each stamped with its
//! state, see `lockstep_operator` in config/iha_machine.yaml).
//!
//! A message counts from the simulated time at which it was recorded: the
//! last `/clock` the bag holds before it (`ros2 bag record -a` records the
//! plant's clock), or, in a bag without `/clock`, its log time after the
//! first message. It takes effect at the first control tick at or after that
//! time, as a controller that received it then would see it; a later message
//! for the same tick wins.

use crate::bag;
use anyhow::{bail, Context as _, Result};
use std::path::Path;
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::rosgraph_msgs::Clock;
use wl_msgs::topics;
use wl_sim::scenario::Profile;

/// The operator's input per control tick, from a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct Replay {
    /// (tick index, message) where the message changes, ticks increasing;
    /// the first is at tick 0 (a standing machine before the first message).
    steps: Vec<(u64, Twist)>,
    /// Control period in plant steps.
    ctrl_every: u64,
    /// Plant step, s.
    step_s: f64,
    /// How many `/cmd_vel` messages the bag held.
    pub messages: usize,
    /// Whether the bag's `/clock` placed them.
    pub clocked: bool,
}

/// Ticks are compared with this slack (stamps travel as nanoseconds).
const TICK_EPS: f64 = 1e-6;

impl Replay {
    /// From `/cmd_vel` messages and `/clock` readings, each with its log
    /// time in ns (in log order), for states every `period_s` made of plant
    /// steps of `step_s`.
    pub fn new(cmd: &[(u64, Twist)], clock: &[(u64, f64)], step_s: f64, period_s: f64) -> Self {
        let ctrl_every = ((period_s / step_s).round() as u64).max(1);
        let first_ns = cmd.first().map_or(0, |c| c.0);
        let mut steps: Vec<(u64, Twist)> = vec![(0, Twist::default())];
        let mut c = 0;
        for &(ns, tw) in cmd {
            let sim_s = if clock.is_empty() {
                (ns - first_ns) as f64 * 1e-9
            } else {
                while c < clock.len() && clock[c].0 <= ns {
                    c += 1;
                }
                if c == 0 {
                    0.0
                } else {
                    clock[c - 1].1
                }
            };
            let tick = (sim_s / period_s - TICK_EPS).ceil().max(0.0) as u64;
            match steps.last_mut() {
                Some(last) if last.0 == tick => last.1 = tw,
                _ => steps.push((tick, tw)),
            }
        }
        steps.dedup_by(|b, a| same(&a.1, &b.1));
        Self {
            steps,
            ctrl_every,
            step_s,
            messages: cmd.len(),
            clocked: !clock.is_empty(),
        }
    }

    /// Reads the `cmd_vel` of namespace `ns` (`/cmd_vel` for `/`,
    /// `/loader1/cmd_vel` for `/loader1`) and `/clock` from a rosbag2 bag
    /// (MCAP or sqlite3).
    pub fn from_bag(path: &Path, ns: &str, step_s: f64, period_s: f64) -> Result<Self> {
        let cmd_vel = topics::CMD_VEL.in_namespace(ns);
        let contents = bag::read(path, &[cmd_vel.as_str(), topics::CLOCK.name])
            .with_context(|| format!("cannot read the bag {}", path.display()))?;
        let (mut cmd, mut clock) = (Vec::new(), Vec::new());
        for m in &contents.messages {
            if m.topic == cmd_vel {
                let tw: Twist = bag::decode(&m.data)
                    .with_context(|| format!("{}: a {} message", path.display(), m.topic))?;
                cmd.push((m.time_ns, tw));
            } else {
                let c: Clock = bag::decode(&m.data)
                    .with_context(|| format!("{}: a {} message", path.display(), m.topic))?;
                clock.push((m.time_ns, c.clock.as_secs_f64()));
            }
        }
        if cmd.is_empty() {
            bail!(
                "{}: the bag holds no {cmd_vel} (a fleet's bag: pick the machine with --namespace)",
                path.display()
            );
        }
        // Storage order is not always log order (several files, sqlite rows).
        cmd.sort_by_key(|c| c.0);
        clock.sort_by_key(|c| c.0);
        if let Some(why) = contents.truncated {
            eprintln!(
                "warning: {}: read up to where it ends early ({why})",
                path.display()
            );
        }
        Ok(Self::new(&cmd, &clock, step_s, period_s))
    }

    /// The message in force at tick `k`.
    pub fn at_tick(&self, k: u64) -> Twist {
        let i = self.steps.partition_point(|s| s.0 <= k);
        self.steps[i.saturating_sub(1)].1
    }

    /// The simulated time of tick `k`, counted as the plant counts it.
    pub fn tick_time_s(&self, k: u64) -> f64 {
        (k * self.ctrl_every) as f64 * self.step_s
    }

    /// The forward speeds as a scenario setpoint profile.
    pub fn speed_profile(&self) -> Profile {
        let mut steps: Vec<(f64, f64)> = Vec::new();
        for &(k, tw) in &self.steps {
            let v = tw.linear.x;
            if steps.last().is_none_or(|l| !same_f64(l.1, v)) {
                steps.push((self.tick_time_s(k), v));
            }
        }
        Profile { steps }
    }

    /// Whether any message steers (the batch simulator replays speeds only).
    pub fn steers(&self) -> bool {
        self.steps.iter().any(|s| s.1.angular.z != 0.0)
    }
}

/// Equal, NaN included (a recorded NaN is replayed as a NaN).
fn same_f64(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

fn same(a: &Twist, b: &Twist) -> bool {
    [a.linear, a.angular]
        .iter()
        .zip([b.linear, b.angular].iter())
        .all(|(x, y)| same_f64(x.x, y.x) && same_f64(x.y, y.y) && same_f64(x.z, y.z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use wl_msgs::geometry_msgs::Vector3;

    fn tw(v: f64) -> Twist {
        Twist {
            linear: Vector3::new(v, 0.0, 0.0),
            angular: Vector3::default(),
        }
    }

    const MS: u64 = 1_000_000;

    #[test]
    fn messages_count_from_the_clock_recorded_before_them_at_the_next_tick() {
        // /clock every 10 ms of sim time, logged 2 ms of wall time apart.
        let clock: Vec<(u64, f64)> = (0..100).map(|i| (i * 2 * MS, i as f64 * 0.01)).collect();
        // Logged just after the clock read 0.10 s and 0.30 s; the second one
        // twice (10 Hz `ros2 topic pub` repeats itself).
        let cmd = [
            (20 * MS + 1, tw(2.0)),
            (60 * MS + 1, tw(3.0)),
            (61 * MS, tw(3.0)),
        ];
        let r = Replay::new(&cmd, &clock, 0.001, 0.01);
        assert!(r.clocked);
        assert_eq!(r.messages, 3);
        assert_eq!(r.at_tick(9).linear.x, 0.0);
        assert_eq!(r.at_tick(10).linear.x, 2.0);
        assert_eq!(r.at_tick(29).linear.x, 2.0);
        assert_eq!(r.at_tick(30).linear.x, 3.0);
        assert_eq!(r.at_tick(10_000).linear.x, 3.0);
        let p = r.speed_profile();
        let t = |k| r.tick_time_s(k);
        assert_eq!(p.steps, vec![(0.0, 0.0), (t(10), 2.0), (t(30), 3.0)]);
        assert!((t(30) - 0.3).abs() < 1e-12);
        assert_eq!(p.at(r.tick_time_s(30)), r.at_tick(30).linear.x);
    }

    #[test]
    fn without_a_clock_the_first_message_is_time_zero_and_times_round_up_to_ticks() {
        let cmd = [(5_000 * MS, tw(1.0)), (5_000 * MS + 15 * MS, tw(2.0))];
        let r = Replay::new(&cmd, &[], 0.001, 0.01);
        assert!(!r.clocked);
        assert_eq!(r.at_tick(0).linear.x, 1.0);
        assert_eq!(r.at_tick(1).linear.x, 1.0);
        // 15 ms after the first: in force from the tick at 20 ms.
        assert_eq!(r.at_tick(2).linear.x, 2.0);
        assert_eq!(
            r.speed_profile().steps,
            vec![(0.0, 1.0), (r.tick_time_s(2), 2.0)]
        );
    }

    #[test]
    fn a_later_message_for_the_same_tick_wins_and_a_nan_is_kept() {
        let cmd = [
            (0, tw(1.0)),
            (MS, tw(f64::NAN)),
            (2 * MS, tw(4.0)),
            (30 * MS, tw(f64::NAN)),
        ];
        let r = Replay::new(&cmd, &[], 0.001, 0.01);
        // 1 ms and 2 ms both count from the tick at 10 ms: the later wins.
        assert_eq!(r.at_tick(0).linear.x, 1.0);
        assert_eq!(r.at_tick(1).linear.x, 4.0);
        assert!(r.at_tick(3).linear.x.is_nan());
        assert!(!r.steers());
    }
}
