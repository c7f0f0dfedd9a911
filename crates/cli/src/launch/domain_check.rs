//! The check before a launch: no other node set's plant on the domain.

use anyhow::{bail, Result};
use ros2_client::dds::rustdds::GUID;
use std::time::Duration;
use wl_msgs::topics;
use wl_node::security::SecurityEnv;
use wl_node::Ros;

/// How long the launcher listens for a node set already on the domain
/// before it starts its own: participants announce themselves at once and
/// their endpoints follow within a few hundred milliseconds on one host.
const DISCOVERY_WAIT: Duration = Duration::from_secs(2);

/// The domain already carries a plant's `/joint_states` in the namespace
/// `ns`: a second node set would pair with the first one (its controllers
/// driving the other plant), so the launch is refused and says how to pick
/// another domain (or namespace: machines in other namespaces are a fleet).
/// Under DDS Security it looks as `/launch` (an unsecured participant sees
/// no secured writer), for as long: a handshake that is not done by then
/// hides the other set.
/// The plants publishing `/joint_states` in the namespace of `ros`: the
/// participants that write its topic (one writer each), the participant
/// `mine` excepted.
pub(super) fn plants_seen(ros: &Ros, mine: Option<GUID>) -> Vec<GUID> {
    let topic = format!("rt{}", ros.topic_name(topics::JOINT_STATES.name));
    let mut out: Vec<GUID> = Vec::new();
    for w in ros.discovered_writers() {
        let g = w.writer_proxy.remote_writer_guid;
        if w.publication_topic_data.topic_name == topic
            && mine.is_none_or(|m| m.prefix != g.prefix)
            && !out.iter().any(|o| o.prefix == g.prefix)
        {
            out.push(g);
        }
    }
    out
}

/// What a second node set on the domain is told (`writer`: the other plant's).
pub(super) fn second_set_message(domain: u16, ros: &Ros, writer: GUID) -> String {
    let other = if domain >= 232 { 0 } else { domain + 1 };
    format!(
        "ROS_DOMAIN_ID {domain} already has a node set: a plant_sim publishes {} (writer {}); \
         a second one would pair with it and drive the other machine. Pick another domain, \
         e.g. `ROS_DOMAIN_ID={other} wheel-loader launch ...` (0-232 on one host), or another namespace \
         (`launch --namespace /loader2`), or stop the other node set",
        ros.topic_name(topics::JOINT_STATES.name),
        wl_node::core::SourceId(Some(ros2_client::Gid::from(writer).to_bytes16()))
    )
}

pub(super) async fn refuse_a_domain_with_a_plant(
    domain: u16,
    ns: &str,
    security: &SecurityEnv,
) -> Result<()> {
    let args = wl_node::RosArgs {
        enclave: Some(wl_node::policy::LAUNCH.into()),
        ..wl_node::RosArgs::default()
    };
    let ros = Ros::open_with("launch_check", ns, domain, &args, security)?;
    let mine = ros.participant_guid();
    let deadline = tokio::time::Instant::now() + DISCOVERY_WAIT;
    let mut found = None;
    while found.is_none() && tokio::time::Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(100)).await;
        found = plants_seen(&ros, Some(mine)).first().copied();
    }
    let refusal = found.map(|g| second_set_message(domain, &ros, g));
    ros.shutdown().await;
    if let Some(why) = refusal {
        bail!(why);
    }
    Ok(())
}
