//! Topics, publishers and subscriptions made from the topic table (its
//! types and QoS), and the cache cap RustDDS puts on a topic's readers.

use super::Ros;
use anyhow::{anyhow, bail, Result};
use ros2_client::{Name, Publisher, Subscription};
use serde::{de::DeserializeOwned, Serialize};
use wl_msgs::topics::Topic;
use wl_msgs::RosType;

/// Samples a recording subscription's topic cache may hold before RustDDS
/// evicts the oldest, taken or not: 500 s of a 100 Hz topic behind, about
/// 25 MB of `/plant_sim/sample` at most.
pub const RECORDING_CACHE_SAMPLES: i32 = 50_000;

impl Ros {
    pub(super) fn topic<M: RosType>(
        &self,
        t: &Topic,
        qos: &ros2_client::QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic> {
        if !t.carries::<M>() {
            bail!("{} carries {}, not {}", t.name, t.ros_type(), M::ros_name());
        }
        // Relative unless global: a namespace moves the whole machine.
        let full = self.topic_name(t.declared_name());
        let name = Name::parse(&full).map_err(|e| anyhow!("bad topic name {full}: {e:?}"))?;
        self.node()?
            .create_topic(&name, t.message_type_name(), qos)
            .map_err(|e| anyhow!("cannot create topic {}: {e}", t.name))
    }

    /// A publisher on `t` with the table's writer QoS.
    pub fn publisher<M: RosType + Serialize>(&mut self, t: &Topic) -> Result<Publisher<M>> {
        let qos = t.qos.writer_profile();
        let topic = self.topic::<M>(t, &qos)?;
        self.node_mut()?
            .create_publisher(&topic, Some(qos))
            .map_err(|e| anyhow!("cannot publish {}: {e}", t.name))
    }

    /// A subscription to `t` with the table's reader QoS.
    pub fn subscription<M: RosType + DeserializeOwned + 'static>(
        &mut self,
        t: &Topic,
    ) -> Result<Subscription<M>> {
        self.subscribe(t, t.qos.reader_profile())
    }

    /// A node's subscription to a topic of the control loop (`/joint_states`,
    /// `/odom`, `/imu`, the two commands): on the wall clock read
    /// best-effort (a best-effort reader matches the reliable writer and
    /// gets the same samples), in lockstep with the table's reader QoS.
    ///
    /// A reliable reader answers every sample's piggybacked heartbeat with
    /// an ACKNACK, which wakes the writer's RustDDS thread once more per
    /// sample and hop; on two cores those wake-ups queue up in the path
    /// of the next sample (docs/measurements.md, "Where the latency
    /// goes"). A repaired sample would come a heartbeat later, when the
    /// next one has replaced it: the cores treat a missing sample as a
    /// late one. Lockstep waits for the answer to each state, so there a
    /// lost sample would stall the run: reliable.
    pub fn loop_subscription<M: RosType + DeserializeOwned + 'static>(
        &mut self,
        t: &Topic,
    ) -> Result<Subscription<M>> {
        let qos = t.qos.reader_profile();
        let qos = if self.lockstep {
            qos
        } else {
            qos.reliability_best_effort()
        };
        self.subscribe(t, qos)
    }

    /// A subscription to `t` read reliably whatever the table says, where the
    /// writer is ours (reliable) and every message counts: a replay's pace.
    pub fn reliable_subscription<M: RosType + DeserializeOwned + 'static>(
        &mut self,
        t: &Topic,
    ) -> Result<Subscription<M>> {
        self.subscribe(t, t.qos.writer_profile())
    }

    /// A subscription to `t` that keeps every sample until it is taken
    /// (history keep-all; the rest of the table's reader QoS): a recorder
    /// that falls behind a lockstep run, which outpaces the wall clock,
    /// must not lose samples to a keep-last depth (the reliable writer
    /// keeps what is not yet acknowledged, the reader what is not taken).
    pub fn recording_subscription<M: RosType + DeserializeOwned + 'static>(
        &mut self,
        t: &Topic,
    ) -> Result<Subscription<M>> {
        let qos = t
            .qos
            .reader_profile()
            .history(ros2_client::qos::History::KeepAll);
        self.raise_cache_cap::<M>(t, &qos, RECORDING_CACHE_SAMPLES)?;
        self.subscribe(t, qos)
    }

    /// A subscription to `t` with the table's reader QoS that a reader
    /// falling up to `samples` behind loses nothing of (`record`, which
    /// must keep every message of a busy machine).
    pub fn lagging_subscription<M: RosType + DeserializeOwned + 'static>(
        &mut self,
        t: &Topic,
        samples: i32,
    ) -> Result<Subscription<M>> {
        let qos = t.qos.reader_profile();
        self.raise_cache_cap::<M>(t, &qos, samples)?;
        self.subscribe(t, qos)
    }

    /// Keep-all or not, RustDDS caps a topic's cache at its resource
    /// limit, 64 samples when none is set, and evicts the oldest even if
    /// no reader has taken them (`TopicCache::remove_changes_before`);
    /// ros2-client's QosProfile cannot carry resource limits. A topic made
    /// through the participant with a limit raises the cap of the one
    /// cache its readers share (seen: 5997 and 11974 of 6000 and 12000
    /// samples recorded at load 19; `record` missing 22 of 760 commands at
    /// load 17). The cache then holds up to `samples` for good.
    pub(super) fn raise_cache_cap<M: RosType>(
        &self,
        t: &Topic,
        qos: &ros2_client::QosProfile,
        samples: i32,
    ) -> Result<()> {
        use ros2_client::dds::rustdds::{
            policy::ResourceLimits, QosPolicyBuilder, TopicDescription, TopicKind,
        };
        let topic = self.topic::<M>(t, qos)?;
        let limits = QosPolicyBuilder::new()
            .resource_limits(ResourceLimits {
                max_samples: samples,
                max_instances: 1,
                max_samples_per_instance: samples,
            })
            .build();
        self.ctx
            .domain_participant()
            .create_topic(
                topic.name(),
                topic.get_type().name().to_owned(),
                &limits,
                TopicKind::NoKey,
            )
            .map(|_| ())
            .map_err(|e| anyhow!("cannot raise the cache of {}: {e}", t.name))
    }

    /// A subscription to the topic `name` (absolute, not remapped) with
    /// `qos`: for a tool that joins a graph it did not define and takes its
    /// topics as it finds them (the Foxglove bridge).
    pub fn subscription_to<M: RosType + DeserializeOwned + 'static>(
        &mut self,
        name: &str,
        qos: ros2_client::QosProfile,
    ) -> Result<Subscription<M>> {
        let n = Name::parse(name).map_err(|e| anyhow!("bad topic name {name}: {e:?}"))?;
        let topic = self
            .node()?
            .create_topic(&n, M::message_type_name(), &qos)
            .map_err(|e| anyhow!("cannot create topic {name}: {e}"))?;
        self.node_mut()?
            .create_subscription(&topic, Some(qos))
            .map_err(|e| anyhow!("cannot subscribe to {name}: {e}"))
    }

    pub(super) fn subscribe<M: RosType + DeserializeOwned + 'static>(
        &mut self,
        t: &Topic,
        qos: ros2_client::QosProfile,
    ) -> Result<Subscription<M>> {
        let topic = self.topic::<M>(t, &qos)?;
        self.node_mut()?
            .create_subscription(&topic, Some(qos))
            .map_err(|e| anyhow!("cannot subscribe to {}: {e}", t.name))
    }
}
