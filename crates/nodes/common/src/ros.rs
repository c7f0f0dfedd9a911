//! The DDS side: domain id, context, node, spinner, and publishers and
//! subscriptions made from the topic table.

use anyhow::{anyhow, bail, Context as _, Result};
use ros2_client::{Context, Name, Node, NodeName, NodeOptions, Publisher, Subscription};
use serde::{de::DeserializeOwned, Serialize};
use std::time::Duration;
use tokio::task::JoinHandle;
use wl_msgs::topics::Topic;
use wl_msgs::RosType;

use crate::dds_watch::DdsWatch;
use crate::graph::Graph;
use crate::security::{Plan, SecurityEnv, SecurityError, Strategy};
use crate::RosArgs;

/// A `ROS_DOMAIN_ID` that is not a domain id.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("ROS_DOMAIN_ID = {value:?}: must be an integer in 0..=232 (RustDDS' port numbers overflow above)")]
pub struct DomainIdError {
    /// The value as given.
    pub value: String,
}

/// The domain id from the value of `ROS_DOMAIN_ID` (unset or empty: 0).
pub fn parse_domain_id(value: Option<&str>) -> Result<u16, DomainIdError> {
    match value.map(str::trim) {
        None | Some("") => Ok(0),
        Some(s) => s
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| DomainIdError { value: s.into() }),
    }
}

/// The domain id from the environment (ros2-client does not read it).
pub fn domain_id() -> Result<u16, DomainIdError> {
    parse_domain_id(std::env::var("ROS_DOMAIN_ID").ok().as_deref())
}

/// Publishes `m` on `t`; a failure (a full reliable window) is logged, not fatal.
pub async fn publish<M: Serialize>(p: &Publisher<M>, m: M, t: &Topic) {
    if let Err(e) = p.async_publish(m).await {
        crate::logging::warn_limited(t.name, &format!("cannot publish {}: {e}", t.name));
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

/// Samples a recording subscription's topic cache may hold before RustDDS
/// evicts the oldest, taken or not: 500 s of a 100 Hz topic behind, about
/// 25 MB of `/plant_sim/sample` at most.
pub const RECORDING_CACHE_SAMPLES: i32 = 50_000;

/// A writer of a recording topic (`/plant_sim/sample`,
/// `/cruise_controller/terms`): the node's own publisher, or (in a composed
/// lockstep run, which outpaces its recorder) a reliable keep-all DDS
/// writer (writer-side history is not matched against readers, so the
/// topic's readers are the same), which never drops a sample the recorder
/// has not acknowledged, and whose acknowledgements can be awaited. Such a writer is not
/// listed under the node in the ROS graph (ros2-client creates it only
/// through the participant): the topic, its type and its data are the same.
pub enum Recording<M: Serialize> {
    /// The node's publisher.
    Node(Publisher<M>),
    /// A DDS writer with acknowledgements.
    Acked(StampedWriter<M>),
}

impl<M: Serialize> Recording<M> {
    /// Publishes `m` on `t`.
    pub async fn publish(&self, m: M, t: &Topic) {
        match self {
            Self::Node(p) => publish(p, m, t).await,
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
            Self::Node(p) => graph.subscription_count(p),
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

/// The participant `plan` asks for, within `discovery`'s range; Permissive
/// falls back to an unsecured one (WARN) when the files are missing or DDS
/// refuses them. Built here rather than by `Context::with_options`, which
/// has no discovery settings.
fn context(
    domain: u16,
    plan: &Plan,
    who: &str,
    discovery: &crate::discovery::Discovery,
    peers: &[std::net::Ipv4Addr],
) -> Result<Context> {
    use ros2_client::dds::rustdds::{
        DomainParticipantBuilder, DomainParticipantSecurityConfigFiles,
    };
    let build = |dpb: DomainParticipantBuilder| {
        let dp = discovery
            .apply(dpb, peers)
            .build()
            .map_err(|e| e.to_string())?;
        Context::from_domain_participant(dp).map_err(|e| e.to_string())
    };
    let plain = || {
        build(DomainParticipantBuilder::new(domain))
            .map_err(|e| anyhow!("cannot open a DDS participant on domain {domain}: {e}"))
    };
    let unsecured = |why: &SecurityError| {
        log::warn!(
            "{who}: ROS_SECURITY_ENABLE=true, ROS_SECURITY_STRATEGY not Enforce: running UNSECURED, as \
             rcl's Permissive strategy does: {why}"
        );
        plain()
    };
    match plan {
        Plan::Off => plain(),
        Plan::Fallback(why) => unsecured(why),
        Plan::Secured {
            enclave,
            dir,
            strategy,
        } => {
            let files =
                DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new());
            match build(DomainParticipantBuilder::new(domain).builtin_security(files)) {
                Ok(c) => {
                    log::info!(
                        "{who}: DDS Security on ({strategy:?}): enclave {enclave} ({})",
                        dir.display()
                    );
                    Ok(c)
                }
                Err(e) => {
                    let why = SecurityError::Refused {
                        enclave: enclave.clone(),
                        dir: dir.clone(),
                        reason: e.to_string(),
                    };
                    match strategy {
                        Strategy::Enforce => Err(why.into()),
                        Strategy::Permissive => unsecured(&why),
                    }
                }
            }
        }
    }
}

/// A node on its own context, with its graph watcher.
pub struct Ros {
    /// First, so that it is dropped (the watch ended) before the participant.
    watch: DdsWatch,
    ctx: Context,
    /// After `ctx`: forwards its announcements to `ROS_STATIC_PEERS`.
    _relay: Option<crate::discovery::Relay>,
    node: Option<Node>,
    graph: Graph,
    watcher: Option<JoinHandle<()>>,
    /// The domain id in use.
    pub domain: u16,
    namespace: String,
    fq_name: String,
    args: RosArgs,
}

impl Ros {
    /// A participant on `ROS_DOMAIN_ID` and the node `/name` on it, with
    /// rosout on; log lines of the project then also go to `/rosout`.
    pub fn new(name: &str) -> Result<Self> {
        Self::on_domain(name, domain_id()?)
    }

    /// Like [`Self::new`] in the namespace `ns` (`/loader1`): the node's
    /// relative topics resolve there.
    pub fn in_namespace(name: &str, ns: &str) -> Result<Self> {
        Self::open(name, ns, domain_id()?, &RosArgs::default())
    }

    /// A tool's node `ns/name` on `ROS_DOMAIN_ID` in the security enclave
    /// `enclave` (unless `ROS_SECURITY_ENCLAVE_OVERRIDE` names another),
    /// with rosout as `rosout` says (a reader-only enclave may not write it).
    pub fn tool(name: &str, ns: &str, enclave: &str, rosout: bool) -> Result<Self> {
        let args = RosArgs {
            enclave: Some(enclave.into()),
            rosout: Some(rosout),
            ..RosArgs::default()
        };
        Self::open(name, ns, domain_id()?, &args)
    }

    /// Like [`Self::new`] on an explicit domain (checked like `ROS_DOMAIN_ID`).
    pub fn on_domain(name: &str, domain: u16) -> Result<Self> {
        Self::open(name, "/", domain, &RosArgs::default())
    }

    /// The node of a loaded [`crate::NodeSetup`]: its name and namespace after
    /// `-r __node:=` / `-r __ns:=`, its topic remaps, rosout as the ROS
    /// arguments say, on `ROS_DOMAIN_ID`.
    pub fn for_setup(setup: &crate::NodeSetup) -> Result<Self> {
        Self::open(&setup.name, &setup.namespace, domain_id()?, &setup.ros)
    }

    /// The node `ns/name` on `domain`, its topics remapped by `args`, with
    /// DDS Security as ROS 2's variables of this process say ([`crate::security`]).
    /// ros2-client's own parameter services are off: they use the Enhanced
    /// service mapping only (docs/dev/ros2-client-notes.md, "Parameters"); [`crate::param_services`] serves them.
    pub fn open(name: &str, ns: &str, domain: u16, args: &RosArgs) -> Result<Self> {
        Self::open_with(name, ns, domain, args, &SecurityEnv::from_env())
    }

    /// [`Self::open`] with the security settings `sec` in place of the
    /// environment's (a test's participants of several identities).
    pub fn open_with(
        name: &str,
        ns: &str,
        domain: u16,
        args: &RosArgs,
        sec: &SecurityEnv,
    ) -> Result<Self> {
        let domain = parse_domain_id(Some(&domain.to_string()))?;
        if !crate::args::valid_token(name) || !crate::args::valid_namespace(ns) {
            bail!("bad node name {ns:?} / {name:?}");
        }
        let plan = sec.plan(args.enclave.as_deref())?;
        let discovery = crate::discovery::Discovery::from_env()?;
        if let Some(w) = discovery.warning() {
            log::warn!("{w}");
        }
        let peers = discovery.peers()?;
        let relay = if peers.is_empty() {
            None
        } else {
            Some(crate::discovery::Relay::start(domain, peers.clone())?)
        };
        // One participant made at a time in this process, so that the threads
        // that appear are this one's (tests open several side by side).
        static OPENING: std::sync::Mutex<()> = std::sync::Mutex::new(());
        let opening = OPENING.lock().unwrap_or_else(|e| e.into_inner());
        let before = crate::dds_watch::rustdds_threads();
        let fq_name = crate::RosArgs::expand(name, ns);
        let ctx = context(domain, &plan, &fq_name, &discovery, &peers)?;
        let watch = DdsWatch::start(&fq_name, before, crate::dds_watch::exit_on_lost);
        drop(opening);
        let node_name =
            NodeName::new(ns, name).map_err(|e| anyhow!("bad node name {ns}/{name}: {e:?}"))?;
        let rosout = args.rosout.unwrap_or(true);
        let node = ctx
            .new_node(
                node_name,
                NodeOptions::new()
                    .enable_rosout(rosout)
                    .start_parameter_services(false),
            )
            .map_err(|e| match plan {
                Plan::Secured { ref enclave, .. } => anyhow!(
                    "cannot create node {name} in enclave {enclave}: {e} (its permissions must allow \
                     publishing rt/parameter_events and ros_discovery_info, and rt/rosout unless \
                     --disable-rosout-logs, which every ros2-client node creates)"
                ),
                _ => anyhow!("cannot create node {name}: {e}"),
            })?;
        if rosout {
            crate::logging::attach_rosout(
                node.logging_handle(),
                crate::logging::logger_name(&fq_name),
            );
        }
        Ok(Self {
            watch,
            ctx,
            _relay: relay,
            node: Some(node),
            graph: Graph::default(),
            watcher: None,
            domain,
            namespace: ns.to_string(),
            fq_name,
            args: args.clone(),
        })
    }

    /// The node's namespace (`/`, `/loader1`).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// The node's fully qualified name.
    pub fn fq_name(&self) -> &str {
        &self.fq_name
    }

    /// A topic's name after the remap rules.
    pub fn topic_name(&self, name: &str) -> String {
        self.args.remapped(name, &self.namespace)
    }

    /// The node.
    pub fn node(&self) -> Result<&Node> {
        self.node.as_ref().context("node already shut down")
    }

    pub(crate) fn node_mut(&mut self) -> Result<&mut Node> {
        self.node.as_mut().context("node already shut down")
    }

    fn topic<M: RosType>(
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
    fn raise_cache_cap<M: RosType>(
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

    fn subscribe<M: RosType + DeserializeOwned + 'static>(
        &mut self,
        t: &Topic,
        qos: ros2_client::QosProfile,
    ) -> Result<Subscription<M>> {
        let topic = self.topic::<M>(t, &qos)?;
        self.node_mut()?
            .create_subscription(&topic, Some(qos))
            .map_err(|e| anyhow!("cannot subscribe to {}: {e}", t.name))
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
    fn stamped_writer_with<M: RosType + Serialize>(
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
            Recording::Node(self.publisher(t)?)
        })
    }

    /// Starts keeping the matches of this node's endpoints ([`Graph`]; in
    /// place of ros2-client's spinner, whose `/clock` reader has the wrong
    /// type). Call after every entity is created.
    pub fn spin(&mut self) -> Result<()> {
        if self.watcher.is_none() {
            let dp = self.ctx.domain_participant();
            self.watcher = Some(tokio::spawn(self.graph.clone().watch(dp)));
        }
        Ok(())
    }

    /// The matches of this node's endpoints (kept once [`Self::spin`] ran).
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// The writers discovered on the domain (remote and our own), for a tool
    /// that joins a graph it did not define.
    pub fn discovered_writers(
        &self,
    ) -> Vec<ros2_client::dds::rustdds::discovery::DiscoveredWriterData> {
        self.ctx.domain_participant().discovered_writers()
    }

    /// The GUID of this node's DDS participant (its endpoints share its prefix).
    pub fn participant_guid(&self) -> ros2_client::dds::rustdds::GUID {
        use ros2_client::dds::rustdds::RTPSEntity;
        self.ctx.domain_participant().guid()
    }

    /// Waits until `ready` holds (polled every 20 ms) or `timeout` passes.
    pub async fn wait_until(
        &self,
        timeout: Duration,
        mut ready: impl FnMut(&Graph) -> bool,
    ) -> Result<bool> {
        let deadline = tokio::time::Instant::now() + timeout;
        while tokio::time::Instant::now() < deadline {
            if ready(&self.graph) {
                return Ok(true);
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        Ok(ready(&self.graph))
    }

    /// The clean shutdown order (ros2-client notes, "Clean shutdown"): the
    /// caller has dropped its publishers and subscriptions; drop the node,
    /// stop the graph watcher, then drop the participant.
    pub async fn shutdown(mut self) {
        crate::logging::detach_rosout();
        drop(self.node.take());
        if let Some(w) = self.watcher.take() {
            w.abort();
            // An aborted task ends at its next await; its result is the abort.
            let _ = w.await;
        }
        drop(self.watch);
        drop(self.ctx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_ids_are_checked() {
        assert_eq!(parse_domain_id(None), Ok(0));
        assert_eq!(parse_domain_id(Some("")), Ok(0));
        assert_eq!(parse_domain_id(Some(" 7 ")), Ok(7));
        assert_eq!(parse_domain_id(Some("232")), Ok(232));
        for bad in ["233", "-1", "x", "65536", "1.5"] {
            let e = parse_domain_id(Some(bad)).unwrap_err();
            assert!(e.to_string().contains("0..=232"), "{e}");
        }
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
