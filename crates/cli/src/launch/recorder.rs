//! The launcher's own DDS node under `--scenario`: it drives `/cmd_vel`,
//! records the plant's samples and the controller's terms, and writes the
//! run's outputs as `simulate` does.

use super::supervise::{find_dead, Proc};
use super::Args;
use anyhow::{bail, Result};
use std::path::PathBuf;
use std::time::{Duration, Instant};
use wl_msgs::geometry_msgs::Twist;
use wl_msgs::rosgraph_msgs::Clock;
use wl_msgs::std_msgs::Float64MultiArray;
use wl_msgs::topics;
use wl_node::security::SecurityEnv;
use wl_node::Ros;
use wl_sim::sample_codec::{decode_sample, decode_terms, TraceJoiner};

/// The launcher's own DDS node: drives /cmd_vel and records the run.
pub(super) struct RecorderNode {
    pub(super) ros: Ros,
    /// `/cmd_vel`, made once the node set's recording writers are matched
    /// ([`Self::open_cmd_vel`]).
    pub(super) vel: Option<ros2_client::Publisher<Twist>>,
    /// A replay's `/cmd_vel`, each message stamped with its state's time.
    pub(super) replay_vel: Option<wl_node::StampedWriter<Twist>>,
    /// Replaying a bag's `/cmd_vel` (`replay_vel` is made with `vel`).
    replay: bool,
    pub(super) samples: ros2_client::Subscription<Float64MultiArray>,
    pub(super) terms: ros2_client::Subscription<Float64MultiArray>,
    /// The plant's clock, which paces a replay.
    pub(super) clock: Option<ros2_client::Subscription<Clock>>,
}

/// What the recorder has taken of the run so far.
pub(super) struct Recorded {
    pub(super) rec: TraceJoiner,
    /// Messages that were not a sample or terms record.
    pub(super) bad: u64,
    /// Stopped by Ctrl-C/SIGTERM before the scenario's end.
    pub(super) interrupted: bool,
}

impl RecorderNode {
    pub(super) fn new(replay: bool, namespace: &str, security: &SecurityEnv) -> Result<Self> {
        let args = wl_node::RosArgs {
            enclave: Some(wl_node::policy::LAUNCH.into()),
            ..wl_node::RosArgs::default()
        };
        let mut ros = Ros::open_with("launch", namespace, wl_node::domain_id()?, &args, security)?;
        // Keep-all: a lockstep run outpaces the recorder when the machine is busy.
        let samples = ros.recording_subscription::<Float64MultiArray>(&topics::PLANT_SAMPLE)?;
        let terms = ros.recording_subscription::<Float64MultiArray>(&topics::CRUISE_TERMS)?;
        let clock = if replay {
            // Reliably: a lost tick only delays the replay, but many would stall it.
            Some(ros.reliable_subscription::<Clock>(&topics::CLOCK)?)
        } else {
            None
        };
        ros.spin()?;
        Ok(Self {
            ros,
            vel: None,
            replay_vel: None,
            replay,
            samples,
            terms,
            clock,
        })
    }

    /// The recording readers have matched the node set's writers (and the
    /// clock reader the plant's).
    fn matched(&self) -> bool {
        let g = self.ros.graph();
        g.publisher_count(&self.samples) >= 1
            && g.publisher_count(&self.terms) >= 1
            && self
                .clock
                .as_ref()
                .is_none_or(|c| g.publisher_count(c) >= 1)
    }

    /// Waits until the recording readers have matched the node set (a
    /// node dying, Ctrl-C or 60 s end it), then makes the `/cmd_vel`
    /// writers. The node that holds the world waits for this writer before
    /// it starts the clock, so its first samples find the recorder's
    /// readers matched on both sides (without a fixed sleep: it waits for
    /// what it needs).
    pub(super) async fn open_cmd_vel(&mut self, procs: &mut [Proc]) -> Result<()> {
        let started = Instant::now();
        let stop = wl_node::shutdown_signal();
        tokio::pin!(stop);
        let mut poll = tokio::time::interval(Duration::from_millis(5));
        let mut looks = 0u32;
        while !self.matched() {
            tokio::select! {
                r = &mut stop => { r?; bail!("stopped before the node set came up"); }
                _ = poll.tick() => {}
            }
            looks += 1;
            if looks.is_multiple_of(20) {
                if let Some(why) = find_dead(procs) {
                    bail!("{why}; stopping the others");
                }
            }
            if started.elapsed() > Duration::from_secs(60) {
                bail!("the node set's recording writers did not match the recorder within 60 s");
            }
        }
        self.vel = Some(self.ros.publisher::<Twist>(&topics::CMD_VEL)?);
        if self.replay {
            self.replay_vel = Some(self.ros.stamped_writer::<Twist>(&topics::CMD_VEL)?);
        }
        Ok(())
    }

    /// Takes what is still in flight, then writes trace.csv, summary.json
    /// and the plots from what was recorded.
    pub(super) async fn finish(
        self,
        s: &crate::simulate::ScenarioSetup,
        got: Recorded,
        a: &Args,
    ) -> Result<()> {
        let Recorded {
            mut rec,
            mut bad,
            interrupted,
        } = got;
        let scn = &s.scenario;
        let period = s.config.cruise.period_s;
        // Terms for the last samples may still be in flight, and samples
        // too: a reliable RustDDS reader hands on what arrives, so a sample
        // repaired after a loss can come after the last one (seen under
        // load: 5997 of 6000 recorded). Drain both until every sample and
        // the terms of its command are in, else for 0.3 s, longer (up to
        // 3 s) while samples are missing.
        let expected = (scn.duration_s / scn.output_period_s).round() as usize;
        let started = Instant::now();
        let draining = |rec: &TraceJoiner| {
            let t = started.elapsed();
            let all = rec.len() >= expected;
            !(all && rec.terms_awaited() == 0)
                && (t < Duration::from_millis(300)
                    || (!interrupted && !all && t < Duration::from_secs(3)))
        };
        while draining(&rec) {
            let mut got = false;
            while let Ok(Some((v, _))) = self.samples.take() {
                got = true;
                match decode_sample(&v.data) {
                    Some((sample, stamp)) => rec.add_sample(sample, stamp),
                    None => bad += 1,
                }
            }
            while let Ok(Some((v, _))) = self.terms.take() {
                got = true;
                if let Some((stamp, t)) = decode_terms(&v.data) {
                    rec.add_terms(stamp, t);
                }
            }
            if !got {
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
        }
        self.shutdown().await;
        let n = rec.len();
        let (trace, missing) = rec.into_trace(s.config.plant.step_s, period);
        eprintln!(
            "launch: recorded {n} of {expected} samples ({missing} without controller terms, {bad} undecodable messages){}",
            if interrupted { "; interrupted, writing what was recorded" } else { "" }
        );
        if trace.samples.is_empty() {
            bail!("nothing was recorded");
        }
        let summary = crate::simulate::summary(s, &trace);
        let out = a
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
        crate::simulate::write_outputs(s, &trace, &summary, &out)?;
        eprintln!(
            "launch: {} through the node set; outputs in {} (trace.csv, summary.json, plots/*.svg)",
            scn.name,
            out.display()
        );
        Ok(())
    }

    pub(super) async fn shutdown(self) {
        drop((
            self.vel,
            self.replay_vel,
            self.samples,
            self.terms,
            self.clock,
        ));
        self.ros.shutdown().await;
    }
}
