//! The scenario run: the recorder's loop over the node set's samples, the
//! setpoint it sends, the replay it paces, and the watch on progress.

use super::recorder::{Recorded, RecorderNode};
use super::replay_driver::ReplayDriver;
use super::supervise::{find_dead, Proc};
use super::Args;
use anyhow::{bail, Result};
use futures::StreamExt;
use std::time::{Duration, Instant};
use wl_msgs::geometry_msgs::{Twist, Vector3};
use wl_msgs::topics;
use wl_node::{next_or_pending, publish};
use wl_sim::sample_codec::{decode_sample, decode_terms, TraceJoiner};

/// Why a scenario run was given up: no simulated progress for `timeout_s`.
fn stall_message(
    timeout_s: f64,
    t: Option<f64>,
    clock_k: Option<u64>,
    sent_to: Option<u64>,
) -> String {
    let at = t.map_or_else(
        || "before the first sample".to_owned(),
        |t| format!("at t = {t:.3} s"),
    );
    let clock = match (clock_k, sent_to) {
        (Some(k), Some(s)) => format!("; /clock at tick {k}, /cmd_vel sent up to tick {s}"),
        (Some(k), None) => format!("; /clock at tick {k}"),
        _ => String::new(),
    };
    format!(
        "no simulated progress for {timeout_s} s {at}{clock}: a node stopped answering, or another \
         node set shares this ROS_DOMAIN_ID (pick another, e.g. ROS_DOMAIN_ID=42); \
         --stall-timeout 0 waits for ever"
    )
}

/// Whether simulated time still advances: the stall timeout, and a
/// progress line every 10 s.
struct Progress {
    /// `--stall-timeout`, s (0: none).
    timeout_s: f64,
    /// Wall-clock instant and simulated time of the last advance.
    advanced_at: Instant,
    advanced_t: Option<f64>,
    /// Wall-clock instant and simulated time of the last progress line.
    reported_at: Instant,
    reported_t: Option<f64>,
}

impl Progress {
    fn new(timeout_s: f64) -> Self {
        Self {
            timeout_s,
            advanced_at: Instant::now(),
            advanced_t: None,
            reported_at: Instant::now(),
            reported_t: None,
        }
    }

    /// Why the run is given up, if simulated time (`now_t`, none before
    /// the first sample) has not advanced for the timeout.
    fn stalled(&mut self, now_t: Option<f64>, replay: Option<&ReplayDriver>) -> Option<String> {
        if now_t != self.advanced_t {
            (self.advanced_at, self.advanced_t) = (Instant::now(), now_t);
        } else if self.timeout_s > 0.0 && self.advanced_at.elapsed().as_secs_f64() > self.timeout_s
        {
            return Some(stall_message(
                self.timeout_s,
                now_t,
                replay.and_then(|r| r.clock_k),
                replay.and_then(|r| r.sent_to),
            ));
        }
        None
    }

    /// Every 10 s: where the run is, and what it waits for if it has not moved.
    fn report(&mut self, last_t: f64, scn: &wl_sim::Scenario, replay: Option<&ReplayDriver>) {
        if self.reported_at.elapsed() <= Duration::from_secs(10) {
            return;
        }
        self.reported_at = Instant::now();
        let stalled = match (self.reported_t == Some(last_t), replay) {
            (false, _) => String::new(),
            (true, None) => "; no progress".into(),
            (true, Some(r)) => match r.clock_k {
                None => "; no progress: no /clock from the plant yet".into(),
                Some(k) => format!(
                    "; no progress: /clock at tick {k}, /cmd_vel sent up to tick {}",
                    r.sent_to.unwrap_or(0)
                ),
            },
        };
        self.reported_t = Some(last_t);
        eprintln!(
            "launch: {} at t = {last_t:.1} / {} s{stalled}",
            scn.name, scn.duration_s
        );
    }
}

/// A second node set that started with this one (both passed the check
/// before the start): two plants' `/joint_states` in this namespace, seen
/// for a second, end the run saying so; their controllers would pair with
/// either plant and neither run could be trusted (or finish: each waits on
/// messages the other takes).
#[derive(Default)]
struct SecondSet {
    checks: u32,
    seen_for: u32,
}

impl SecondSet {
    /// Looked at once a second (every tenth check).
    fn check(&mut self, ros: &wl_node::Ros) -> Option<String> {
        self.checks += 1;
        if !self.checks.is_multiple_of(10) {
            return None;
        }
        let plants = super::domain_check::plants_seen(ros, None);
        if plants.len() < 2 {
            self.seen_for = 0;
            return None;
        }
        self.seen_for += 1;
        (self.seen_for >= 2)
            .then(|| super::domain_check::second_set_message(ros.domain, ros, plants[1]))
    }
}

impl RecorderNode {
    /// Runs the scenario through the node set: sends the setpoint (or the
    /// replay), records until the plant reaches the scenario's end, and
    /// writes the outputs; a node's death or a stall ends it with an error.
    pub(super) async fn drive(
        mut self,
        s: &crate::simulate::ScenarioSetup,
        replay: Option<&crate::replay::Replay>,
        procs: &mut [Proc],
        a: &Args,
    ) -> Result<()> {
        if let Err(e) = self.open_cmd_vel(procs).await {
            self.shutdown().await;
            return Err(e);
        }
        let scn = &s.scenario;
        let period = s.config.cruise.period_s;
        let twist = |t: f64| Twist {
            linear: Vector3::new(scn.setpoint_mps.at(t), 0.0, 0.0),
            angular: Vector3::default(),
        };
        let mut rec = TraceJoiner::new();
        let (mut bad, mut last_t) = (0u64, 0.0f64);
        let mut done = false;
        let mut interrupted = false;
        let mut failure = None;
        {
            let mut driver = replay
                .zip(self.replay_vel.as_ref())
                .map(|(r, w)| ReplayDriver::new(r, w, period));
            let mut clock_stream = self.clock.as_ref().map(|c| Box::pin(c.async_stream()));
            let mut sample_stream = Box::pin(self.samples.async_stream());
            let mut terms_stream = Box::pin(self.terms.async_stream());
            let stop = wl_node::shutdown_signal();
            tokio::pin!(stop);
            let mut keepalive = tokio::time::interval(Duration::from_millis(50));
            let mut check = tokio::time::interval(Duration::from_millis(100));
            let mut progress = Progress::new(a.stall_timeout);
            let mut second_set = SecondSet::default();
            while !done {
                tokio::select! {
                    biased;
                    r = &mut stop => { r?; interrupted = true; break; }
                    m = terms_stream.next() => match m {
                        Some(Ok((v, _))) => match decode_terms(&v.data) {
                            Some((stamp, t)) => rec.add_terms(stamp, t),
                            None => bad += 1,
                        },
                        Some(Err(_)) => bad += 1,
                        None => break,
                    },
                    m = sample_stream.next() => match m {
                        Some(Ok((v, _))) => match decode_sample(&v.data) {
                            Some((sample, stamp)) => {
                                last_t = last_t.max(sample.state.t_s);
                                rec.add_sample(sample, stamp);
                                // The next tick's setpoint, before its state goes out
                                // (in lockstep the controllers read the scenario's).
                                if let Some(vel) = self.vel.as_ref().filter(|_| !a.lockstep) {
                                    publish(vel, twist(last_t + period), &topics::CMD_VEL).await;
                                }
                                done = last_t >= scn.duration_s - 0.5 * scn.output_period_s;
                            }
                            None => bad += 1,
                        },
                        Some(Err(_)) => bad += 1,
                        None => break,
                    },
                    m = next_or_pending(clock_stream.as_mut()) => match (m, driver.as_mut()) {
                        (Some(Ok((c, _))), Some(d)) => d.on_clock(&c).await,
                        (Some(_), _) => {}
                        (None, _) => break,
                    },
                    _ = keepalive.tick(), if replay.is_none() => if let Some(vel) = &self.vel {
                        let t = if rec.is_empty() { 0.0 } else { last_t + period };
                        publish(vel, twist(t), &topics::CMD_VEL).await;
                    },
                    _ = check.tick() => {
                        if let Some(d) = driver.as_mut() {
                            d.on_check().await;
                        }
                        if let Some(why) = find_dead(procs) { failure = Some(why); break; }
                        if let Some(why) = second_set.check(&self.ros) { failure = Some(why); break; }
                        let now_t = (!rec.is_empty()).then_some(last_t);
                        if let Some(why) = progress.stalled(now_t, driver.as_ref()) {
                            failure = Some(why);
                            break;
                        }
                        progress.report(last_t, scn, driver.as_ref());
                    }
                }
            }
        }
        if let Some(why) = failure {
            self.shutdown().await;
            bail!("{why}; stopping the others");
        }
        let got = Recorded {
            rec,
            bad,
            interrupted,
        };
        self.finish(s, got, a).await
    }
}
