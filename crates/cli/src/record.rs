//! `wheel-loader record`: `ros2 bag record` for users without ROS. Joins the
//! graph as node `/wheel_loader_record`, subscribes to the node set's topics
//! (from the topic table, each with its reader QoS) and writes a rosbag2
//! bag in MCAP storage ([`crate::bag`]) until Ctrl-C/SIGTERM or `--duration`.
//! The samples come as CDR bytes from [`crate::tap`], as the Foxglove
//! bridge's do.

use crate::bag::BagWriter;
use crate::tap;
use anyhow::{bail, Context as _, Result};
use futures::stream::StreamExt;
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
    /// The machine's namespace (`/loader1`, as `launch --namespace`): its
    /// topics are recorded under their names there (`/loader1/odom`);
    /// `--topics` names them as the table does (`/odom`).
    #[arg(long, value_name = "NS", default_value = "/", value_parser = crate::launch::parse_namespace)]
    pub namespace: String,
    /// The DDS Security enclave when `ROS_SECURITY_ENABLE=true`
    /// (`ROS_SECURITY_ENCLAVE_OVERRIDE` wins); the shipped policy's
    /// `/recorder` may only read.
    #[arg(long, default_value = wl_node::policy::RECORDER)]
    pub enclave: String,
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
    let mut writer = BagWriter::create(&a.out, selected, &a.namespace)?;
    // No /rosout (its lines go to stderr): under DDS Security the
    // recorder's enclave may only read.
    let mut ros = Ros::tool("wheel_loader_record", &a.namespace, &a.enclave, false)?;
    let subs = selected
        .iter()
        .map(|t| tap::subscribe(&mut ros, t))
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
            futures::stream::select_all(subs.iter().enumerate().map(|(i, s)| s.stream(i)));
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
