//! `wheel-loader bridge` (and `launch --foxglove`): a live view of the graph
//! in Foxglove or Lichtblick, as `foxglove_bridge` gives one. Joins the
//! domain as node `/foxglove_bridge`, finds every topic that has a writer,
//! and serves each as a channel of the Foxglove WebSocket protocol (the
//! `foxglove` crate's server): schema encoding `ros2msg` with the type's full
//! definition from `wl_msgs::definitions`, message encoding `cdr`, the
//! samples' bytes as they were on the wire ([`crate::tap`], shared with
//! `record`), log time = the time the bridge received them. Topics of types
//! this project has no layout of are named once and left out, as
//! `foxglove_bridge` leaves out types it has no definition of.
//!
//! Each topic is read with the QoS its writers offer, as rosbag2 and
//! `foxglove_bridge` adapt it: reliable if every writer is, transient-local
//! if every writer is (so a latched `/terrain_ahead` arrives), keep-last 25.
//!
//! The server listens on loopback by default: a viewer on another machine
//! needs an explicit `--listen 0.0.0.0:8765` (the protocol has no
//! authentication). Under `launch --isolated` the nodes live in a private
//! network namespace whose loopback is not the host's; [`forward`] carries
//! the connections in (docs/interop.md, "Foxglove").

pub mod forward;

use crate::tap::{self, AnySub};
use anyhow::{anyhow, bail, Context as _, Result};
use foxglove::{PartialMetadata, RawChannel, Schema, WebSocketServer};
use futures::stream::{SelectAll, StreamExt};
use ros2_client::dds::rustdds::policy;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;
use std::collections::{BTreeMap, BTreeSet};
use std::future::Future;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use wl_node::Ros;

/// Where Foxglove looks first (its "Foxglove WebSocket" connection default).
pub const DEFAULT_LISTEN: &str = "127.0.0.1:8765";

/// Arguments of `bridge`.
#[derive(clap::Args)]
pub struct Args {
    /// Address and port of the WebSocket server (loopback by default; the
    /// protocol has no authentication).
    #[arg(long, default_value = DEFAULT_LISTEN, value_name = "ADDR:PORT")]
    pub listen: SocketAddr,
    /// Stop after this many seconds (default: at Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
}

/// `wheel-loader bridge`.
pub fn run(a: &Args) -> Result<()> {
    if let Some(d) = a.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be a positive number of seconds, not {d}");
        }
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    rt.block_on(async {
        let server = Server::start(a.listen).await?;
        let stop = async {
            match a.duration {
                Some(d) => {
                    tokio::time::sleep(Duration::from_secs_f64(d)).await;
                    Ok(())
                }
                None => wl_node::shutdown_signal().await,
            }
        };
        server.serve(stop).await
    })
}

/// A running bridge on its own thread (`launch --foxglove`); stopped and
/// joined when dropped.
pub struct Background {
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// Starts the bridge on a thread of its own (its own runtime, so the
/// launcher's loops never wait for it) and returns once it listens, or with
/// the reason it cannot (address in use, no DDS participant). With `socket`
/// it also serves that Unix socket ([`forward`], an isolated launch).
pub fn start_background(listen: SocketAddr, socket: Option<PathBuf>) -> Result<Background> {
    let (ready_tx, ready_rx) = std::sync::mpsc::channel::<Result<()>>();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let thread = std::thread::Builder::new()
        .name("foxglove-bridge".into())
        .spawn(move || {
            let rt = match tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            {
                Ok(rt) => rt,
                Err(e) => {
                    let _ = ready_tx.send(Err(anyhow!("cannot start the bridge's runtime: {e}")));
                    return;
                }
            };
            rt.block_on(async move {
                let started = Server::start(listen).await.and_then(|s| {
                    if let Some(path) = &socket {
                        tokio::spawn(forward::namespace_side(path, s.addr)?);
                    }
                    Ok(s)
                });
                let server = match started {
                    Ok(s) => {
                        let _ = ready_tx.send(Ok(()));
                        s
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                let stop = async {
                    // A dropped sender (the launcher gone) stops it too.
                    let _ = stop_rx.await;
                    Ok(())
                };
                if let Err(e) = server.serve(stop).await {
                    eprintln!("bridge: stopped: {e:#}");
                }
            })
        })
        .context("cannot start the bridge's thread")?;
    match ready_rx.recv() {
        Ok(Ok(())) => Ok(Background {
            stop: Some(stop_tx),
            thread: Some(thread),
        }),
        Ok(Err(e)) => {
            let _ = thread.join();
            Err(e)
        }
        Err(_) => {
            let _ = thread.join();
            bail!("the bridge's thread ended before it listened")
        }
    }
}

impl Drop for Background {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A topic as the graph offers it: its writers' types and QoS.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Offered {
    /// Every writer is reliable.
    pub reliable: bool,
    /// Every writer is transient-local.
    pub transient_local: bool,
}

/// `geometry_msgs::msg::dds_::Twist_` → `geometry_msgs/msg/Twist` (the DDS
/// type name rmw gives a ROS message type), else `None`.
pub fn ros_type(dds_type: &str) -> Option<String> {
    let (pkg, rest) = dds_type.split_once("::msg::dds_::")?;
    let name = rest.strip_suffix('_')?;
    let ident = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    (ident(pkg) && ident(name) && !name.contains("::")).then(|| format!("{pkg}/msg/{name}"))
}

/// `rt/cmd_vel` → `/cmd_vel`: ROS topics only (not services, `rq/`/`rr/`,
/// nor the DDS-only `ros_discovery_info`).
pub fn ros_topic(dds_topic: &str) -> Option<String> {
    let n = dds_topic.strip_prefix("rt/")?;
    (!n.is_empty()).then(|| format!("/{n}"))
}

/// The graph's topics from its writers: (ROS name, ROS type) → QoS on offer.
/// A topic of the node set's table keeps the table's durability (a volatile
/// reader matches every writer; transient-local only where the table
/// latches), so the first writer found cannot decide it for later ones.
pub fn offered<'a>(
    writers: impl IntoIterator<Item = (&'a str, &'a str, bool, bool)>,
) -> BTreeMap<(String, String), Offered> {
    let mut out: BTreeMap<(String, String), Offered> = BTreeMap::new();
    for (topic, dds_type, reliable, transient_local) in writers {
        let (Some(name), Some(ty)) = (ros_topic(topic), ros_type(dds_type)) else {
            continue;
        };
        let latched = wl_msgs::topics::TOPICS
            .iter()
            .chain([&wl_msgs::topics::ROSOUT])
            .find(|t| t.name == name)
            .map_or(transient_local, |t| {
                t.qos.durability == wl_msgs::topics::Durability::TransientLocal
            });
        out.entry((name, ty))
            .and_modify(|o| {
                o.reliable &= reliable;
                o.transient_local &= transient_local && latched;
            })
            .or_insert(Offered {
                reliable,
                transient_local: transient_local && latched,
            });
    }
    out
}

/// The reader QoS that matches every writer on offer.
pub fn reader_qos(o: &Offered) -> QosProfile {
    let p = QosProfile::subscription_default()
        .history(History::KeepLast { depth: 25 })
        .durability(if o.transient_local {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        });
    if o.reliable {
        p.reliability_reliable(WhenFull::DEFAULT)
    } else {
        p.reliability_best_effort()
    }
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// The WebSocket server and the node that feeds it.
struct Server {
    ws: foxglove::WebSocketServerHandle,
    ctx: Arc<foxglove::Context>,
    ros: Ros,
    addr: SocketAddr,
}

impl Server {
    async fn start(listen: SocketAddr) -> Result<Self> {
        let ctx = foxglove::Context::new();
        let ws = WebSocketServer::new()
            .name("wheel-loader")
            .bind(listen.ip().to_string(), listen.port())
            .context(&ctx)
            .start()
            .await
            .map_err(|e| anyhow!("cannot serve the Foxglove WebSocket on {listen}: {e}"))?;
        let addr = SocketAddr::new(listen.ip(), ws.port());
        let ros = Ros::new("foxglove_bridge")?;
        eprintln!(
            "bridge: Foxglove WebSocket on ws://{addr} (ROS_DOMAIN_ID {}); open it in Foxglove or Lichtblick",
            ros.domain
        );
        Ok(Self { ws, ctx, ros, addr })
    }

    /// Bridges until `stop` resolves; new topics are taken up every 0.5 s.
    async fn serve(mut self, stop: impl Future<Output = Result<()>>) -> Result<()> {
        let mut subs: Vec<AnySub> = Vec::new();
        let mut channels: Vec<Arc<RawChannel>> = Vec::new();
        let mut seen: BTreeSet<(String, String)> = BTreeSet::new();
        let mut streams = SelectAll::new();
        let mut bad = 0u64;
        let mut scan = tokio::time::interval(Duration::from_millis(500));
        tokio::pin!(stop);
        let outcome = loop {
            tokio::select! {
                biased;
                r = &mut stop => break r,
                _ = scan.tick() => {
                    let writers = self.ros.discovered_writers();
                    let mine = self.ros.participant_guid().prefix;
                    let graph = offered(writers.iter().filter(|w| w.writer_proxy.remote_writer_guid.prefix != mine).map(|w| {
                        let p = &w.publication_topic_data;
                        (
                            p.topic_name.as_str(),
                            p.type_name.as_str(),
                            matches!(p.reliability, Some(policy::Reliability::Reliable { .. })),
                            matches!(p.durability, Some(policy::Durability::TransientLocal)),
                        )
                    }));
                    for ((name, ty), o) in graph {
                        if !seen.insert((name.clone(), ty.clone())) {
                            continue;
                        }
                        match self.bridge(&name, &ty, &o) {
                            Ok(Some((sub, ch))) => {
                                streams.push(sub.stream(channels.len()));
                                subs.push(sub);
                                channels.push(ch);
                            }
                            Ok(None) => eprintln!("bridge: {name} ({ty}) left out: this project has no layout of the type"),
                            Err(e) => eprintln!("bridge: {name} ({ty}) left out: {e:#}"),
                        }
                    }
                }
                Some((i, r)) = streams.next() => match r {
                    Ok(bytes) => channels[i].log_with_meta(&bytes, PartialMetadata { log_time: Some(now_ns()) }),
                    Err(_) => bad += 1,
                },
            }
        };
        eprintln!(
            "bridge: stopping ({} channels{})",
            channels.len(),
            if bad > 0 {
                format!("; {bad} undecodable samples")
            } else {
                String::new()
            }
        );
        self.ws.stop().wait().await;
        drop(streams);
        drop(channels);
        drop(subs);
        self.ros.shutdown().await;
        outcome
    }

    /// Subscribes to one topic and advertises it, or `None` for a type
    /// without layout or definition.
    fn bridge(
        &mut self,
        name: &str,
        ty: &str,
        o: &Offered,
    ) -> Result<Option<(AnySub, Arc<RawChannel>)>> {
        let Some(def) = wl_msgs::definitions::full_definition(ty).filter(|_| tap::has_layout(ty))
        else {
            return Ok(None);
        };
        let Some(sub) = tap::subscribe_any(&mut self.ros, name, ty, reader_qos(o))? else {
            return Ok(None);
        };
        let ch = self
            .ctx
            .channel_builder(name)
            .message_encoding("cdr")
            .schema(Schema::new(ty, "ros2msg", def.into_bytes()))
            .build_raw()
            .map_err(|e| anyhow!("cannot advertise: {e}"))?;
        eprintln!(
            "bridge: {name} ({ty}, {}{})",
            if o.reliable {
                "reliable"
            } else {
                "best-effort"
            },
            if o.transient_local {
                ", transient-local"
            } else {
                ""
            }
        );
        Ok(Some((sub, ch)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_names_map_to_ros_names() {
        assert_eq!(
            ros_type("geometry_msgs::msg::dds_::Twist_").as_deref(),
            Some("geometry_msgs/msg/Twist")
        );
        assert_eq!(
            ros_type("rcl_interfaces::srv::dds_::GetParameters_Request_"),
            None
        );
        assert_eq!(ros_type("geometry_msgs::msg::dds_::Twist"), None);
        assert_eq!(ros_type("a::msg::dds_::b::c_"), None);
        assert_eq!(
            ros_topic("rt/plant_sim/sample").as_deref(),
            Some("/plant_sim/sample")
        );
        assert_eq!(ros_topic("rq/plant_sim/get_parametersRequest"), None);
        assert_eq!(ros_topic("ros_discovery_info"), None);
        assert_eq!(ros_topic("rt/"), None);
    }

    #[test]
    fn a_topic_is_read_as_its_weakest_writer_offers() {
        let g = offered([
            ("rt/odom", "nav_msgs::msg::dds_::Odometry_", true, false),
            (
                "rt/cmd_vel",
                "geometry_msgs::msg::dds_::Twist_",
                true,
                false,
            ),
            (
                "rt/cmd_vel",
                "geometry_msgs::msg::dds_::Twist_",
                false,
                false,
            ),
            ("rt/terrain_ahead", "nav_msgs::msg::dds_::Path_", true, true),
            // Latched by its writer, volatile in the table: read volatile.
            (
                "rt/parameter_events",
                "rcl_interfaces::msg::dds_::ParameterEvent_",
                true,
                true,
            ),
            ("rt/other", "std_msgs::msg::dds_::String_", true, true),
            // A /clock of the wrong type is another (topic, type): kept apart.
            ("rt/clock", "rosgraph_msgs::msg::dds_::Clock_", true, false),
            (
                "rt/clock",
                "builtin_interfaces::msg::dds_::Time_",
                false,
                false,
            ),
            (
                "rq/x/get_parametersRequest",
                "rcl_interfaces::srv::dds_::GetParameters_Request_",
                true,
                false,
            ),
        ]);
        let get = |n: &str, t: &str| g.get(&(n.to_string(), t.to_string())).cloned();
        assert_eq!(g.len(), 7);
        assert_eq!(
            get("/parameter_events", "rcl_interfaces/msg/ParameterEvent"),
            Some(Offered {
                reliable: true,
                transient_local: false
            })
        );
        assert_eq!(
            get("/other", "std_msgs/msg/String"),
            Some(Offered {
                reliable: true,
                transient_local: true
            })
        );
        assert_eq!(
            get("/odom", "nav_msgs/msg/Odometry"),
            Some(Offered {
                reliable: true,
                transient_local: false
            })
        );
        assert_eq!(
            get("/cmd_vel", "geometry_msgs/msg/Twist"),
            Some(Offered {
                reliable: false,
                transient_local: false
            })
        );
        assert_eq!(
            get("/terrain_ahead", "nav_msgs/msg/Path"),
            Some(Offered {
                reliable: true,
                transient_local: true
            })
        );
        assert!(get("/clock", "builtin_interfaces/msg/Time").is_some());
    }

    #[test]
    fn every_type_of_the_node_set_has_a_definition_to_advertise() {
        for t in wl_msgs::topics::TOPICS {
            let def = wl_msgs::definitions::full_definition(&t.ros_type());
            assert!(def.is_some_and(|d| !d.is_empty()), "{}", t.ros_type());
        }
    }
}
