//! `wheel-loader record`: `ros2 bag record` for users without ROS. Joins the
//! graph as node `/wheel_loader_record`, subscribes to the node set's topics
//! (from the topic table, each with its reader QoS) and writes a rosbag2
//! bag in MCAP storage ([`crate::bag`]) until Ctrl-C/SIGTERM or `--duration`.
//!
//! ros2-client hands out decoded messages, so each is serialized again with
//! the same CDR codec RustDDS uses; for these plain (final, XCDR1) types that
//! gives the bytes that were on the wire.

use crate::bag::{self, BagWriter};
use anyhow::{bail, Context as _, Result};
use futures::stream::{LocalBoxStream, StreamExt};
use ros2_client::Subscription;
use serde::{de::DeserializeOwned, Serialize};
use std::path::PathBuf;
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use wl_msgs::topics::{self, Topic};
use wl_node::Ros;

/// Arguments of `record`.
#[derive(clap::Args)]
pub struct Args {
    /// Bag directory to create (must not exist).
    #[arg(long)]
    pub out: PathBuf,
    /// Topics to record, comma-separated (default: every topic of the node set).
    #[arg(long, value_delimiter = ',')]
    pub topics: Vec<String>,
    /// Stop after this many seconds (default: at Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
}

/// The node set's topics named in `names` (all if empty), in table order.
pub fn select(names: &[String]) -> Result<Vec<Topic>> {
    for n in names {
        if !topics::TOPICS.iter().any(|t| t.name == n) {
            let known: Vec<&str> = topics::TOPICS.iter().map(|t| t.name).collect();
            bail!(
                "{n} is not a topic of the node set (known: {})",
                known.join(", ")
            );
        }
    }
    Ok(topics::TOPICS
        .iter()
        .filter(|t| names.is_empty() || names.iter().any(|n| n == t.name))
        .copied()
        .collect())
}

type Encoded = (usize, Result<Vec<u8>>);

fn typed<M: Serialize + DeserializeOwned + 'static>(
    s: &Subscription<M>,
    index: usize,
) -> LocalBoxStream<'_, Encoded> {
    s.async_stream()
        .map(move |r| {
            let bytes = r
                .map_err(|e| anyhow::anyhow!("{e}"))
                .and_then(|(m, _)| bag::encode(&m));
            (index, bytes)
        })
        .boxed_local()
}

/// A subscription of any of the node set's message types.
macro_rules! any_subscription {
    ($($variant:ident => $ty:ty),* $(,)?) => {
        enum AnySub { $($variant(Subscription<$ty>)),* }

        fn subscribe(ros: &mut Ros, t: &Topic) -> Result<AnySub> {
            $(if t.carries::<$ty>() {
                return Ok(AnySub::$variant(ros.subscription::<$ty>(t)?));
            })*
            bail!("{}: no message type for {}", t.name, t.ros_type())
        }

        fn stream(s: &AnySub, index: usize) -> LocalBoxStream<'_, Encoded> {
            match s { $(AnySub::$variant(s) => typed(s, index)),* }
        }
    };
}

any_subscription! {
    Twist => wl_msgs::geometry_msgs::Twist,
    JointState => wl_msgs::sensor_msgs::JointState,
    Odometry => wl_msgs::nav_msgs::Odometry,
    Imu => wl_msgs::sensor_msgs::Imu,
    Path => wl_msgs::nav_msgs::Path,
    Float64MultiArray => wl_msgs::std_msgs::Float64MultiArray,
    DiagnosticArray => wl_msgs::diagnostic_msgs::DiagnosticArray,
    Log => wl_msgs::rcl_interfaces::Log,
    Clock => wl_msgs::rosgraph_msgs::Clock,
    ParameterEvent => wl_msgs::rcl_interfaces::ParameterEvent,
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// `wheel-loader record`.
pub fn run(a: &Args) -> Result<()> {
    if let Some(d) = a.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration must be a positive number of seconds, not {d}");
        }
    }
    let selected = select(&a.topics)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the runtime")?;
    rt.block_on(record(a, &selected))
}

async fn record(a: &Args, selected: &[Topic]) -> Result<()> {
    let mut writer = BagWriter::create(&a.out, selected)?;
    let mut ros = Ros::new("wheel_loader_record")?;
    let subs = selected
        .iter()
        .map(|t| subscribe(&mut ros, t))
        .collect::<Result<Vec<_>>>()?;
    ros.spin()?;
    eprintln!(
        "record: {} topics on ROS_DOMAIN_ID {} into {}{}",
        selected.len(),
        ros.domain,
        a.out.display(),
        match a.duration {
            Some(d) => format!(" for {d} s"),
            None => " until Ctrl-C".into(),
        }
    );
    let mut bad = 0u64;
    let outcome: Result<()> = async {
        let mut all =
            futures::stream::select_all(subs.iter().enumerate().map(|(i, s)| stream(s, i)));
        let stop = wl_node::shutdown_signal();
        tokio::pin!(stop);
        let until = async {
            match a.duration {
                Some(d) => tokio::time::sleep(Duration::from_secs_f64(d)).await,
                None => std::future::pending().await,
            }
        };
        tokio::pin!(until);
        let mut flush = tokio::time::interval(Duration::from_secs(1));
        loop {
            tokio::select! {
                biased;
                r = &mut stop => { r?; eprintln!("record: stopping"); break; }
                _ = &mut until => break,
                m = all.next() => match m {
                    Some((i, Ok(bytes))) => writer.write(i, now_ns(), &bytes)?,
                    Some((i, Err(e))) => {
                        bad += 1;
                        log::warn!("bad {} sample: {e}", selected[i].name);
                    }
                    None => break,
                },
                _ = flush.tick() => writer.flush()?,
            }
        }
        Ok(())
    }
    .await;
    let counts = writer.counts();
    let closed = writer.finish();
    drop(subs);
    ros.shutdown().await;
    outcome?;
    closed?;
    let listed: Vec<String> = counts.iter().map(|(t, n)| format!("{t} {n}")).collect();
    eprintln!(
        "record: wrote {} messages ({}){}",
        counts.iter().map(|c| c.1).sum::<u64>(),
        listed.join(", "),
        if bad > 0 {
            format!("; {bad} undecodable")
        } else {
            String::new()
        }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_are_chosen_from_the_table() {
        assert_eq!(
            select(&[]).map(|v| v.len()).ok(),
            Some(topics::TOPICS.len())
        );
        let two = select(&["/odom".into(), "/cmd_vel".into()]).unwrap_or_default();
        assert_eq!(
            two.iter().map(|t| t.name).collect::<Vec<_>>(),
            ["/cmd_vel", "/odom"]
        );
        let e = select(&["/nope".into()])
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("/nope is not a topic") && e.contains("/joint_states"),
            "{e}"
        );
    }
}
