//! `--cmd-vel-bag`: a bag's `/cmd_vel` played into the node set, paced by
//! the plant's `/clock`.

use crate::replay::Replay;
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::rosgraph_msgs::Clock;
use wl_node::StampedWriter;

/// How many control periods a replay's messages run ahead of the plant's
/// `/clock`: the plant never waits for one, and the writer's history (keep
/// last 10) holds every one not yet taken.
const REPLAY_AHEAD: u64 = 4;

/// Where a replay stands against the plant's clock.
pub(super) struct ReplayDriver<'a> {
    replay: &'a Replay,
    writer: &'a StampedWriter<Twist>,
    period_s: f64,
    /// The last tick sent.
    pub(super) sent_to: Option<u64>,
    /// The plant's latest `/clock` tick.
    pub(super) clock_k: Option<u64>,
    /// `clock_k` at the last check (the same again: no progress).
    checked_k: Option<u64>,
}

impl<'a> ReplayDriver<'a> {
    pub(super) fn new(replay: &'a Replay, writer: &'a StampedWriter<Twist>, period_s: f64) -> Self {
        Self {
            replay,
            writer,
            period_s,
            sent_to: None,
            clock_k: None,
            checked_k: None,
        }
    }

    /// The plant's clock moved: send the ticks up to `REPLAY_AHEAD` past it.
    pub(super) async fn on_clock(&mut self, c: &Clock) {
        let k = (c.clock.as_secs_f64() / self.period_s).round().max(0.0) as u64;
        self.clock_k = self.clock_k.max(Some(k));
        let from = self.sent_to.map_or(0, |s| s + 1);
        self.sent_to = self.sent_to.max(self.play(from, k + REPLAY_AHEAD).await);
    }

    /// The periodic check: with no progress since the last one (or none
    /// yet), a message may have been lost, or sent before its readers
    /// matched; send the window again (a node keeps one message per tick).
    pub(super) async fn on_check(&mut self) {
        if self.clock_k == self.checked_k {
            let from = self.clock_k.unwrap_or(0);
            let to = self.sent_to.unwrap_or(0).max(from + REPLAY_AHEAD);
            self.sent_to = self.sent_to.max(self.play(from, to).await);
        }
        self.checked_k = self.clock_k;
    }

    /// Publishes the replay's ticks `from..=to`, each stamped with its
    /// state's time; the last one sent.
    async fn play(&self, from: u64, to: u64) -> Option<u64> {
        for k in from..=to {
            self.writer
                .publish_at(self.replay.at_tick(k), self.replay.tick_time_s(k))
                .await;
        }
        (to >= from).then_some(to)
    }
}
