//! Timers that follow the node's clock: the system clock, or with
//! `use_sim_time` the plant's `/clock` (rosgraph_msgs/Clock). ros2-client's
//! own `/clock` reader uses another type and never matches a standard
//! publisher (docs/dev/ros2-client-notes.md, "Simulated time"), so the node subscribes itself.

use anyhow::Result;
use ros2_client::Subscription;
use std::time::Duration;
use wl_msgs::rosgraph_msgs::Clock;
use wl_msgs::topics;

/// A periodic timer on the node's clock.
pub struct Timer {
    period_s: f64,
    wall: tokio::time::Interval,
    clock: Option<Subscription<Clock>>,
    now_s: f64,
    next_s: f64,
}

impl Timer {
    /// A timer every `period_s`; with `use_sim_time` it subscribes to `/clock`.
    pub fn new(ros: &mut crate::Ros, period_s: f64, use_sim_time: bool) -> Result<Self> {
        let clock = if use_sim_time {
            Some(ros.subscription::<Clock>(&topics::CLOCK)?)
        } else {
            None
        };
        Ok(Self {
            period_s,
            wall: tokio::time::interval(Duration::from_secs_f64(period_s)),
            clock,
            now_s: 0.0,
            next_s: 0.0,
        })
    }

    /// Simulated time of the last `/clock` sample (0 before the first, and
    /// without `use_sim_time`).
    pub fn sim_now_s(&self) -> f64 {
        self.now_s
    }

    /// Resolves at the next period of the clock (cancel-safe: a `/clock`
    /// sample is only taken when it is used).
    pub async fn tick(&mut self) {
        let Some(sub) = &self.clock else {
            self.wall.tick().await;
            return;
        };
        loop {
            match sub.async_take().await {
                Ok((c, _)) => {
                    let t = c.clock.as_secs_f64();
                    crate::logging::set_sim_time(
                        i64::from(c.clock.sec) * 1_000_000_000 + i64::from(c.clock.nanosec),
                    );
                    self.now_s = t;
                    if t + 1e-9 >= self.next_s {
                        self.next_s = ((t / self.period_s).floor() + 1.0) * self.period_s;
                        return;
                    }
                }
                Err(e) => crate::logging::warn_limited(
                    topics::CLOCK.name,
                    &format!("bad {} sample: {e}", topics::CLOCK.name),
                ),
            }
        }
    }
}

/// The node's monotonic wall time, the one place a node reads the system
/// clock: the cores get `now` from it as the time since the node started.
#[derive(Debug, Clone, Copy)]
pub struct Monotonic {
    start: std::time::Instant,
}

impl Monotonic {
    /// Starts counting now.
    pub fn start() -> Self {
        Self {
            start: std::time::Instant::now(),
        }
    }

    /// The time since the start.
    pub fn now(&self) -> Duration {
        self.start.elapsed()
    }

    /// A message received now, from the writer `info` names.
    pub fn rx(&self, info: &ros2_client::MessageInfo) -> wl_node_core::Rx {
        wl_node_core::Rx {
            now: self.now(),
            source: wl_node_core::SourceId(Some(info.publisher_gid().to_bytes16())),
        }
    }

    /// Something received now from no known writer (an undecodable sample).
    pub fn rx_now(&self) -> wl_node_core::Rx {
        wl_node_core::Rx::at(self.now())
    }
}

/// A tokio interval every `period_s` that skips the ticks it missed (a
/// stalled node does not fire a burst of them after).
pub fn every(period_s: f64) -> tokio::time::Interval {
    let mut i = tokio::time::interval(Duration::from_secs_f64(period_s));
    i.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    i
}
