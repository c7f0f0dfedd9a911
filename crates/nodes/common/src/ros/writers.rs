//! Writers: publishing that logs rather than fails, writers whose samples
//! carry a source timestamp of our choosing, and the recording topics'
//! writers whose acknowledgements can be awaited.

use super::Ros;
use anyhow::{anyhow, Result};
use ros2_client::Publisher;
use serde::Serialize;
use std::time::Duration;
use wl_msgs::topics::{Durability, Topic};
use wl_msgs::RosType;

/// Publishes `m` on `t`; a failure (a full reliable window) is logged, not fatal.
pub async fn publish<M: Serialize>(p: &Publisher<M>, m: M, t: &Topic) {
    if let Err(e) = p.async_publish(m).await {
        crate::logging::warn_limited(t.name, &format!("cannot publish {}: {e}", t.name));
    }
}

/// A node's publisher that hands a message to DDS only while a reader is
/// matched, as rclcpp's intra-process publisher goes to the middleware only
/// when a subscription outside the process exists. A volatile sample that
/// no reader has matched reaches no one, so skipping it changes nothing a
/// reader can see (one that matches gets the messages from then on, as
/// before) and saves its encoding and the writer's work: most of a
/// composed lockstep run's time (docs/measurements.md, "Lockstep").
/// Latched (transient-local) topics are always written, for the readers
/// that join later.
pub struct Writer<M: Serialize> {
    p: Publisher<M>,
    topic: Topic,
    graph: crate::Graph,
}

impl<M: Serialize> Writer<M> {
    /// Readers matched (as the participant's graph counts them).
    pub fn readers(&self) -> usize {
        self.graph.subscription_count(&self.p)
    }

    /// Publishes what `make` builds, when anyone can receive it.
    pub async fn publish_with(&self, make: impl FnOnce() -> M) {
        if self.topic.qos.durability == Durability::TransientLocal || self.readers() > 0 {
            publish(&self.p, make(), &self.topic).await;
        }
    }
}

/// See [`Ros::stamped_writer`].
pub struct StampedWriter<M: Serialize> {
    w: ros2_client::dds::rustdds::no_key::DataWriterCdr<M>,
    topic: Topic,
}

impl<M: Serialize> StampedWriter<M> {
    /// Publishes `m` with the source timestamp `t_s` after the epoch.
    pub async fn publish_at(&self, m: M, t_s: f64) {
        let ts = ros2_client::dds::rustdds::Timestamp::from_ticks(timestamp_ticks(t_s));
        if let Err(e) = self.w.async_write(m, Some(ts)).await {
            crate::logging::warn_limited(
                self.topic.name,
                &format!("cannot publish {}: {e}", self.topic.name),
            );
        }
    }
}

/// A writer of a recording topic (`/plant_sim/sample`,
/// `/cruise_controller/terms`): the node's own publisher, or (in a composed
/// lockstep run, which outpaces its recorder) a reliable keep-all DDS
/// writer (writer-side history is not matched against readers, so the
/// topic's readers are the same), which never drops a sample the recorder
/// has not acknowledged, and whose acknowledgements can be awaited. Such a writer is not
/// listed under the node in the ROS graph (ros2-client creates it only
/// through the participant): the topic, its type and its data are the same.
pub enum Recording<M: Serialize> {
    /// The node's publisher, written while a reader is matched ([`Writer`]).
    Node(Writer<M>),
    /// A DDS writer with acknowledgements.
    Acked(StampedWriter<M>),
}

impl<M: Serialize> Recording<M> {
    /// Publishes `m` on `t`.
    pub async fn publish(&self, m: M, t: &Topic) {
        match self {
            Self::Node(w) => w.publish_with(|| m).await,
            Self::Acked(w) => {
                let now = ros2_client::dds::rustdds::Timestamp::now();
                if let Err(e) = w.w.async_write(m, Some(now)).await {
                    crate::logging::warn_limited(
                        t.name,
                        &format!("cannot publish {}: {e}", t.name),
                    );
                }
            }
        }
    }

    /// Waits, at most `max`, until every matched reader has acknowledged
    /// all that was written; true when it has (always, for `Node`).
    pub async fn acknowledged(&self, max: Duration) -> bool {
        match self {
            Self::Node(_) => true,
            Self::Acked(w) => tokio::time::timeout(max, w.w.async_wait_for_acknowledgments())
                .await
                .is_ok_and(|r| r.unwrap_or(false)),
        }
    }

    /// Readers matched, as the participant's `graph` counts them.
    pub fn subscription_count(&self, graph: &crate::Graph) -> usize {
        match self {
            Self::Node(w) => w.readers(),
            Self::Acked(w) => {
                use ros2_client::dds::rustdds::RTPSEntity;
                graph.writer_matches(w.w.guid())
            }
        }
    }
}

/// RTPS time (seconds << 32 | 2^-32 fractions) of `t_s` ≥ 0 seconds.
fn timestamp_ticks(t_s: f64) -> u64 {
    let t = t_s.max(0.0);
    let secs = t.floor();
    ((secs as u64) << 32) + ((t - secs) * 4_294_967_296.0).round() as u64
}

impl Ros {
    /// A [`Writer`] on `t` with the table's writer QoS (its matches are
    /// known once [`Ros::spin`] runs).
    pub fn writer<M: RosType + Serialize>(&mut self, t: &Topic) -> Result<Writer<M>> {
        Ok(Writer {
            p: self.publisher(t)?,
            topic: *t,
            graph: self.graph().clone(),
        })
    }

    /// A writer on `t` whose samples carry a DDS source timestamp of our
    /// choosing (the simulated time they are for): ros2-client's publishers
    /// stamp the wall clock. Not listed in `ros_discovery_info`.
    pub fn stamped_writer<M: RosType + Serialize>(
        &mut self,
        t: &Topic,
    ) -> Result<StampedWriter<M>> {
        self.stamped_writer_with(t, None)
    }

    /// [`Self::stamped_writer`] with the topic's QoS modified by `over`.
    pub(super) fn stamped_writer_with<M: RosType + Serialize>(
        &mut self,
        t: &Topic,
        over: Option<&ros2_client::dds::rustdds::QosPolicies>,
    ) -> Result<StampedWriter<M>> {
        let qos = t.qos.writer_profile();
        let topic = self.topic::<M>(t, &qos)?;
        let dds_qos = ros2_client::dds::rustdds::QosPolicies::from(&qos);
        let dds_qos = over.map_or(dds_qos.clone(), |o| dds_qos.modify_by(o));
        let w = self
            .ctx
            .domain_participant()
            .create_publisher(&dds_qos)
            .and_then(|p| p.create_datawriter_no_key_cdr::<M>(&topic, Some(dds_qos.clone())))
            .map_err(|e| anyhow!("cannot publish {}: {e}", t.name))?;
        Ok(StampedWriter { w, topic: *t })
    }

    /// A writer of the recording topic `t` ([`Recording`]; `acked`: one
    /// whose acknowledgements can be awaited).
    pub fn recording_writer<M: RosType + Serialize>(
        &mut self,
        t: &Topic,
        acked: bool,
    ) -> Result<Recording<M>> {
        Ok(if acked {
            use ros2_client::dds::rustdds::{policy::History, QosPolicyBuilder};
            let keep_all = QosPolicyBuilder::new().history(History::KeepAll).build();
            Recording::Acked(self.stamped_writer_with(t, Some(&keep_all))?)
        } else {
            Recording::Node(self.writer(t)?)
        })
    }
}

#[cfg(test)]
mod stamp_tests {
    use super::timestamp_ticks;
    use ros2_client::dds::rustdds::Timestamp;
    use ros2_client::ROSTime;

    #[test]
    fn a_stamped_time_comes_back_to_the_nanosecond() {
        for t in [0.0, 0.01, 0.5, 12.34, 3599.99] {
            let ts = Timestamp::from_ticks(timestamp_ticks(t));
            let ns = ROSTime::try_from(ts).map(|r| r.to_nanos()).unwrap_or(-1);
            assert!((ns as f64 * 1e-9 - t).abs() < 2e-9, "{t}: {ns} ns");
        }
    }
}
