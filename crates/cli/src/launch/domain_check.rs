//! The check before a launch: no other node set's plant on the domain.

use anyhow::{bail, Result};
use ros2_client::dds::rustdds::GUID;
use std::time::Duration;
use wl_msgs::topics;
use wl_node::security::SecurityEnv;
use wl_node::Ros;

/// The longest the launcher listens for a node set already on the domain
/// before it starts its own (the whole wait under DDS Security or with
/// static peers, where discovery is slower than [`ANSWER_WINDOW`] says).
const DISCOVERY_WAIT: Duration = Duration::from_secs(2);

/// How long after the listening participant is made the others have to
/// answer it: RustDDS announces a new participant 100 ms after it is made,
/// and every participant that hears of a new one answers 10 ms later (its
/// quick response), its endpoints following at once. Measured on the
/// project's 2-core VM at load 8: a plant that was up is seen 100-200 ms
/// after the listener is made (docs/measurements.md, "Lockstep").
const ANSWER_WINDOW: Duration = Duration::from_millis(300);

/// No participant or endpoint new for this long: discovery has settled.
const QUIET: Duration = Duration::from_millis(50);

/// How often the discovered endpoints are looked at.
const POLL: Duration = Duration::from_millis(10);

/// What discovery has shown the listener so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(super) struct Seen {
    /// Other participants that answered.
    pub(super) participants: usize,
    /// Of those, the ones none of whose writers are known yet.
    pub(super) without_writers: usize,
    /// Other participants' writers.
    pub(super) writers: usize,
    /// A plant's `/joint_states` writer in the namespace.
    pub(super) plant: Option<GUID>,
}

/// The check's verdict at one look.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Verdict {
    /// Listen on.
    Wait,
    /// Discovery has settled (or the bound passed) without a plant.
    Clear,
    /// A plant is on the domain: this writer.
    Plant(GUID),
}

/// When discovery has settled: every participant that answered within
/// the answer window has shown its writers, and nothing new came for
/// [`QUIET`]; at the latest after [`DISCOVERY_WAIT`].
#[derive(Debug)]
pub(super) struct Settling {
    /// Wait the whole bound (DDS Security, static peers).
    full_wait: bool,
    last: (usize, usize),
    changed_at: Duration,
}

impl Settling {
    pub(super) fn new(full_wait: bool) -> Self {
        Self {
            full_wait,
            last: (0, 0),
            changed_at: Duration::ZERO,
        }
    }

    /// The verdict on `seen` at `elapsed` since the listener was made.
    pub(super) fn verdict(&mut self, elapsed: Duration, seen: &Seen) -> Verdict {
        if let Some(g) = seen.plant {
            return Verdict::Plant(g);
        }
        let now = (seen.participants, seen.writers);
        if now != self.last {
            (self.last, self.changed_at) = (now, elapsed);
        }
        let settled = !self.full_wait
            && elapsed >= ANSWER_WINDOW
            && seen.without_writers == 0
            && elapsed.saturating_sub(self.changed_at) >= QUIET;
        if settled || elapsed >= DISCOVERY_WAIT {
            Verdict::Clear
        } else {
            Verdict::Wait
        }
    }
}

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

/// What discovery has shown `ros` of the others.
fn seen(ros: &Ros) -> Seen {
    let mine = ros.participant_guid();
    let writers: Vec<GUID> = ros
        .discovered_writers()
        .iter()
        .map(|w| w.writer_proxy.remote_writer_guid)
        .filter(|g| g.prefix != mine.prefix)
        .collect();
    let others: Vec<GUID> = ros
        .graph()
        .participants()
        .into_iter()
        .filter(|p| p.prefix != mine.prefix)
        .collect();
    Seen {
        participants: others.len(),
        without_writers: others
            .iter()
            .filter(|p| !writers.iter().any(|w| w.prefix == p.prefix))
            .count(),
        writers: writers.len(),
        plant: plants_seen(ros, Some(mine)).first().copied(),
    }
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

/// The domain already carries a plant's `/joint_states` in the namespace
/// of `ros` (the launcher's own participant, spinning, made just now): a
/// second node set would pair with the first one (its controllers driving
/// the other plant), so the launch is refused and says how to pick another
/// domain (or namespace: machines in other namespaces are a fleet). It
/// listens until discovery has settled ([`Settling`]). Under DDS Security
/// it looks as `/launch` (an unsecured participant sees no secured writer),
/// for the whole [`DISCOVERY_WAIT`]: a handshake that is not done by then
/// hides the other set.
pub(super) async fn refuse_a_domain_with_a_plant(ros: &Ros, security: &SecurityEnv) -> Result<()> {
    let slow = security.enable
        || !wl_node::discovery::Discovery::from_env()?
            .peers()?
            .is_empty();
    let mut settling = Settling::new(slow);
    let started = tokio::time::Instant::now();
    let mut poll = tokio::time::interval(POLL);
    loop {
        poll.tick().await;
        match settling.verdict(started.elapsed(), &seen(ros)) {
            Verdict::Wait => {}
            Verdict::Clear => return Ok(()),
            Verdict::Plant(g) => bail!(second_set_message(ros.domain, ros, g)),
        }
    }
}

/// [`refuse_a_domain_with_a_plant`] on a participant of its own (a launch
/// without a recorder).
pub(super) async fn refuse_on_own_participant(
    domain: u16,
    ns: &str,
    security: &SecurityEnv,
) -> Result<()> {
    let args = wl_node::RosArgs {
        enclave: Some(wl_node::policy::LAUNCH.into()),
        ..wl_node::RosArgs::default()
    };
    let mut ros = Ros::open_with("launch_check", ns, domain, &args, security)?;
    ros.spin()?;
    let verdict = refuse_a_domain_with_a_plant(&ros, security).await;
    ros.shutdown().await;
    verdict
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: fn(u64) -> Duration = Duration::from_millis;

    /// The verdicts at each look of `looks` (elapsed ms, what was seen).
    fn verdicts(full_wait: bool, looks: &[(u64, Seen)]) -> Vec<Verdict> {
        let mut s = Settling::new(full_wait);
        looks
            .iter()
            .map(|(t, seen)| s.verdict(MS(*t), seen))
            .collect()
    }

    fn seen(participants: usize, without_writers: usize, writers: usize) -> Seen {
        Seen {
            participants,
            without_writers,
            writers,
            plant: None,
        }
    }

    #[test]
    fn an_empty_domain_is_clear_once_the_answer_window_has_passed() {
        let v = verdicts(
            false,
            &[
                (10, seen(0, 0, 0)),
                (290, seen(0, 0, 0)),
                (300, seen(0, 0, 0)),
            ],
        );
        assert_eq!(v, [Verdict::Wait, Verdict::Wait, Verdict::Clear]);
    }

    #[test]
    fn a_participant_that_answered_is_waited_for_until_its_writers_are_known() {
        // Answered at 150 ms; its writers still unknown at 600 ms; known at 700.
        let v = verdicts(
            false,
            &[
                (150, seen(1, 1, 0)),
                (600, seen(1, 1, 0)),
                (700, seen(1, 0, 12)),
                (740, seen(1, 0, 12)),
                (750, seen(1, 0, 12)),
            ],
        );
        assert_eq!(
            v,
            [
                Verdict::Wait,
                Verdict::Wait,
                Verdict::Wait,
                Verdict::Wait,
                Verdict::Clear
            ]
        );
    }

    #[test]
    fn writers_still_arriving_hold_the_verdict() {
        let v = verdicts(
            false,
            &[
                (300, seen(1, 0, 3)),
                (320, seen(1, 0, 9)),
                (360, seen(1, 0, 9)),
                (370, seen(1, 0, 9)),
            ],
        );
        assert_eq!(
            v,
            [Verdict::Wait, Verdict::Wait, Verdict::Wait, Verdict::Clear]
        );
    }

    #[test]
    fn a_plant_refuses_at_once_and_the_bound_ends_any_wait() {
        let g = GUID::from_bytes([7; 16]);
        let plant = Seen {
            plant: Some(g),
            ..seen(1, 0, 15)
        };
        assert_eq!(verdicts(false, &[(120, plant)]), [Verdict::Plant(g)]);
        // A participant whose writers never come, or a secured domain: the bound.
        assert_eq!(
            verdicts(false, &[(1999, seen(1, 1, 0)), (2000, seen(1, 1, 0))]),
            [Verdict::Wait, Verdict::Clear]
        );
        assert_eq!(
            verdicts(
                true,
                &[
                    (300, seen(0, 0, 0)),
                    (1999, seen(0, 0, 0)),
                    (2000, seen(0, 0, 0))
                ]
            ),
            [Verdict::Wait, Verdict::Wait, Verdict::Clear]
        );
    }
}
