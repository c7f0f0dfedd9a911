//! The DDS side: domain id, context, node, spinner, and publishers and
//! subscriptions made from the topic table.

use anyhow::{anyhow, bail, Context as _, Result};
use ros2_client::{Context, Node, NodeName, NodeOptions};
use std::time::Duration;
use tokio::task::JoinHandle;

use crate::dds_watch::DdsWatch;
use crate::graph::Graph;
use crate::security::{Plan, SecurityEnv};
use crate::RosArgs;

mod domain;
mod endpoints;
mod participant;
mod writers;

pub use domain::{domain_id, parse_domain_id, DomainIdError};
use participant::context;
pub use writers::{publish, Recording, StampedWriter, Writer};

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
    /// The node runs in lockstep ([`Self::loop_subscription`] then reads reliably).
    lockstep: bool,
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
        let mut ros = Self::open(&setup.name, &setup.namespace, domain_id()?, &setup.ros)?;
        ros.lockstep = setup.node_ros().lockstep;
        Ok(ros)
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
            lockstep: false,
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
