//! Who may drive a node: each input a core consumes is locked onto the one
//! writer it first heard (DDS names every writer by its GUID, which each
//! receipt carries, [`crate::Rx::source`]). A second writer on the same
//! input is a foreign publisher: reported as an ERROR naming its GUID, on
//! `/rosout` at once and in the node's next `/diagnostics`, and its samples
//! are refused (with `foreign_publishers: warn`, reported at WARN and
//! taken).
//!
//! A node that restarts comes back with a new GUID, and a killed writer is
//! reported lost only when its participant's lease runs out (RustDDS
//! announces 50 s). The lock is therefore handed over when the locked writer
//! has been silent for the hand-over time (the controller's
//! `guard.state_timeout_s`, after which its loss is already reported) and
//! a writer that was never reported as foreign speaks, or at once when the
//! shell learns from discovery that the locked writer is gone
//! ([`SourceLock::lost`]). A writer refused while the locked one was alive
//! never inherits the lock.

use crate::{Outbox, Rx, SourceId, Throttle};
use std::collections::BTreeSet;
use std::fmt;
use std::time::Duration;
use wl_params::ForeignPublishers;

/// At most this many foreign writers are remembered per input (an
/// attacker making writers in a loop does not grow the node's memory);
/// beyond it they are counted.
pub const MAX_REMEMBERED: usize = 64;

impl fmt::Display for SourceId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            None => f.write_str("in-memory"),
            Some(b) => {
                // The GUID prefix (participant) and the entity id, in hex.
                for x in &b[..12] {
                    write!(f, "{x:02x}")?;
                }
                f.write_str(".")?;
                for x in &b[12..] {
                    write!(f, "{x:02x}")?;
                }
                Ok(())
            }
        }
    }
}

/// The lock of one input onto its writer.
#[derive(Debug, Clone)]
pub struct SourceLock {
    topic: String,
    policy: ForeignPublishers,
    handover: Option<Duration>,
    /// The writer followed, and when it was last heard.
    locked: Option<(SourceId, Duration)>,
    foreign: BTreeSet<SourceId>,
    foreign_count: u64,
    refused: u64,
    /// Reported since the last diagnostics.
    alarm: Option<String>,
    repeat: Throttle,
}

impl SourceLock {
    /// The lock of `topic`; `handover`: how long the locked writer must be
    /// silent before a new one may take over (`None`: only when it is lost,
    /// for inputs that are quiet by nature, such as `/parameter_events`).
    pub fn new(topic: &str, policy: ForeignPublishers, handover: Option<Duration>) -> Self {
        Self {
            topic: topic.to_string(),
            policy,
            handover,
            locked: None,
            foreign: BTreeSet::new(),
            foreign_count: 0,
            refused: 0,
            alarm: None,
            repeat: Throttle::per_second(),
        }
    }

    /// The writer followed.
    pub fn locked(&self) -> Option<SourceId> {
        self.locked.map(|l| l.0)
    }

    /// Samples refused so far.
    pub fn refused(&self) -> u64 {
        self.refused
    }

    /// Distinct foreign writers seen so far.
    pub fn foreign_writers(&self) -> u64 {
        self.foreign_count
    }

    /// Whether the sample received `rx` is to be used; what it has to say
    /// (a foreign writer, a hand-over) goes to `out`.
    pub fn admit<M>(&mut self, rx: Rx, out: &mut Outbox<M>) -> bool {
        let Some((locked, last)) = self.locked else {
            self.locked = Some((rx.source, rx.now));
            return true;
        };
        if rx.source == locked {
            self.locked = Some((locked, rx.now));
            return true;
        }
        let silent = rx.now.saturating_sub(last);
        let known_foreign = self.foreign.contains(&rx.source);
        if !known_foreign && self.handover.is_some_and(|h| silent > h) {
            out.warn(format!(
                "{}: writer {locked} silent for {:.2} s; following the new writer {} (a restarted node)",
                self.topic,
                silent.as_secs_f64(),
                rx.source
            ));
            self.locked = Some((rx.source, rx.now));
            return true;
        }
        let take = self.policy == ForeignPublishers::Warn;
        if !take {
            self.refused += 1;
        }
        let what = if take {
            "its samples are taken (foreign_publishers: warn)"
        } else {
            "its samples are refused"
        };
        let text = format!(
            "foreign publisher on {}: writer {} besides {locked}, the one followed; {what}",
            self.topic, rx.source
        );
        if !known_foreign {
            if self.foreign.len() < MAX_REMEMBERED {
                self.foreign.insert(rx.source);
            }
            self.foreign_count += 1;
            // Its repeats are rate limited from now on.
            let _ = self.repeat.admit(rx.now, &text);
            if take {
                out.warn(text.clone());
            } else {
                out.error(text.clone());
            }
            self.alarm = Some(text);
        } else if let Some(line) = self.repeat.admit(rx.now, &text) {
            self.alarm = Some(text);
            if take {
                out.warn(line);
            } else {
                out.error(line);
            }
        }
        take
    }

    /// Discovery says `source` is gone: if it was the writer followed, the
    /// next writer that speaks takes over.
    pub fn lost(&mut self, source: SourceId) {
        if self.locked.is_some_and(|l| l.0 == source) {
            self.locked = None;
        }
        self.foreign.remove(&source);
    }

    /// What was reported since the last call (for `/diagnostics`), and at
    /// which level.
    pub fn take_alarm(&mut self) -> Option<(crate::DiagLevel, String)> {
        let level = match self.policy {
            ForeignPublishers::Refuse => crate::DiagLevel::Error,
            ForeignPublishers::Warn => crate::DiagLevel::Warn,
        };
        self.alarm.take().map(|a| (level, a))
    }
}

impl crate::RunConfig {
    /// The lock of `topic` for the node `index` (`wl_params::NODE_NAMES`
    /// order), with its `foreign_publishers`; `quiet`: an input that is
    /// silent by nature, handed over only when its writer is lost.
    pub fn source_lock(&self, index: usize, topic: &str, quiet: bool) -> SourceLock {
        let c = &self.config;
        let policy = c
            .ros
            .get(index)
            .map_or(ForeignPublishers::Refuse, |r| r.foreign_publishers);
        let handover = Duration::from_secs_f64(c.cruise.params.guard.state_timeout_s.max(0.0));
        SourceLock::new(topic, policy, (!quiet).then_some(handover))
    }

    /// The stamp margins of the node `index`.
    pub fn stamp_margins(&self, index: usize) -> crate::StampMargins {
        let d = crate::StampMargins::default();
        self.config
            .ros
            .get(index)
            .map_or(d, |r| crate::StampMargins {
                back_s: r.stamp_back_s,
                ahead_s: r.stamp_ahead_s,
                ..d
            })
    }
}

/// The locks of a core's inputs, reported together.
#[derive(Debug, Clone, Default)]
pub struct Locks(Vec<SourceLock>);

impl Locks {
    /// One more input, its index in [`Self::get`].
    pub fn add(&mut self, lock: SourceLock) -> usize {
        self.0.push(lock);
        self.0.len() - 1
    }

    /// The lock `i`.
    pub fn get(&mut self, i: usize) -> &mut SourceLock {
        &mut self.0[i]
    }

    /// Whether the sample received `rx` on input `i` is to be used, and
    /// whether it came from a foreign writer not seen before (to be
    /// reported on `/diagnostics` at once).
    pub fn admit<M>(&mut self, i: usize, rx: Rx, out: &mut Outbox<M>) -> (bool, bool) {
        let before = self.foreign_writers();
        let ok = self.0[i].admit(rx, out);
        (ok, self.foreign_writers() > before)
    }

    /// Every input's lock.
    pub fn iter(&self) -> impl Iterator<Item = &SourceLock> {
        self.0.iter()
    }

    /// A writer is gone, for every input.
    pub fn lost(&mut self, source: SourceId) {
        for l in &mut self.0 {
            l.lost(source);
        }
    }

    /// The worst of what was reported since the last call, all inputs.
    pub fn take_alarm(&mut self) -> Option<(crate::DiagLevel, String)> {
        let mut worst: Option<(crate::DiagLevel, String)> = None;
        for l in &mut self.0 {
            if let Some(a) = l.take_alarm() {
                match &mut worst {
                    Some(w) if w.0 >= a.0 => {
                        w.1.push_str("; ");
                        w.1.push_str(&a.1);
                    }
                    _ => worst = Some(a),
                }
            }
        }
        worst
    }

    /// Samples refused, all inputs.
    pub fn refused(&self) -> u64 {
        self.0.iter().map(SourceLock::refused).sum()
    }

    /// Foreign writers seen, all inputs.
    pub fn foreign_writers(&self) -> u64 {
        self.0.iter().map(SourceLock::foreign_writers).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rx(ms: u64, who: u8) -> Rx {
        Rx {
            now: Duration::from_millis(ms),
            source: SourceId(Some([who; 16])),
        }
    }

    #[test]
    fn a_second_writer_is_refused_named_once_and_a_silent_one_is_replaced() {
        let mut out: Outbox<()> = Outbox::default();
        let mut l = SourceLock::new(
            "/x",
            ForeignPublishers::Refuse,
            Some(Duration::from_millis(500)),
        );
        assert!(l.admit(rx(0, 1), &mut out));
        for t in 1..100 {
            assert!(l.admit(rx(10 * t, 1), &mut out));
            assert!(!l.admit(rx(10 * t + 5, 2), &mut out), "foreign taken");
        }
        let lines: Vec<_> = out.drain().collect();
        assert_eq!(
            lines.len(),
            1,
            "named once, repeats rate-limited: {lines:?}"
        );
        assert!(format!("{:?}", lines[0]).contains(&"02".repeat(12)));
        assert_eq!(l.refused(), 99);
        assert_eq!(l.take_alarm().map(|a| a.0), Some(crate::DiagLevel::Error));
        // Writer 1 falls silent: writer 2, refused while 1 was alive, does
        // not inherit the lock; a new writer 3 (a restart) does.
        assert!(!l.admit(rx(2000, 2), &mut out));
        assert!(l.admit(rx(2000, 3), &mut out));
        assert_eq!(l.locked(), Some(SourceId(Some([3; 16]))));
        assert!(
            !l.admit(rx(2010, 1), &mut out),
            "the old one is foreign now"
        );
        // Discovery says 3 is gone: the next writer locks at once.
        l.lost(SourceId(Some([3; 16])));
        assert!(l.admit(rx(2020, 4), &mut out));
    }

    #[test]
    fn warn_mode_takes_the_samples_and_quiet_inputs_hand_over_only_when_lost() {
        let mut out: Outbox<()> = Outbox::default();
        let mut l = SourceLock::new("/parameter_events", ForeignPublishers::Warn, None);
        assert!(l.admit(rx(0, 1), &mut out));
        assert!(l.admit(rx(60_000, 2), &mut out), "warn takes it");
        assert_eq!(l.locked(), Some(SourceId(Some([1; 16]))), "still 1");
        assert_eq!(l.take_alarm().map(|a| a.0), Some(crate::DiagLevel::Warn));
        let mut r = SourceLock::new("/parameter_events", ForeignPublishers::Refuse, None);
        assert!(r.admit(rx(0, 1), &mut out));
        assert!(
            !r.admit(rx(600_000, 5), &mut out),
            "silence alone hands nothing over"
        );
        r.lost(SourceId(Some([1; 16])));
        assert!(r.admit(rx(600_001, 6), &mut out));
    }
}
