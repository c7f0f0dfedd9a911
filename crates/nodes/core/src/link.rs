//! The plant's view of the control loop on the wall clock: whether the
//! controller's commands keep coming, and how long they take.

use crate::DiagLevel;
use std::time::Duration;

/// Latencies (state published → command received), in microseconds.
#[derive(Debug, Default, Clone)]
pub struct Latencies {
    us: Vec<u64>,
}

impl Latencies {
    /// One more.
    pub fn add(&mut self, d: Duration) {
        self.us.push(d.as_micros().min(u128::from(u64::MAX)) as u64);
    }
    /// How many.
    pub fn len(&self) -> usize {
        self.us.len()
    }
    /// None yet.
    pub fn is_empty(&self) -> bool {
        self.us.is_empty()
    }
    /// The `q` quantile (0..=1), nearest rank, in µs.
    pub fn quantile(&self, q: f64) -> Option<u64> {
        let mut v = self.us.clone();
        v.sort_unstable();
        let n = v.len();
        (n > 0).then(|| v[((q * n as f64).ceil() as usize).clamp(1, n) - 1])
    }
    /// All of them, in arrival order.
    pub fn values(&self) -> &[u64] {
        &self.us
    }
}

/// Whether the controller's commands keep coming (wall clock).
#[derive(Debug, Clone)]
pub struct CommandLink {
    timeout: Duration,
    last: Option<Duration>,
    /// Since when none has come (flagged).
    lost_since: Option<Duration>,
    /// A gap that ended since the last report: its length.
    ended_gap_s: Option<f64>,
}

impl CommandLink {
    /// Flags a gap longer than `timeout_s`.
    pub fn new(timeout_s: f64) -> Self {
        Self {
            timeout: Duration::from_secs_f64(timeout_s.max(0.0)),
            last: None,
            lost_since: None,
            ended_gap_s: None,
        }
    }

    /// A command arrived at `now`: the length of the gap it ends, if one
    /// was flagged.
    pub fn arrived(&mut self, now: Duration) -> Option<f64> {
        let gap = self.lost_since.take().map(|since| {
            let from = self.last.unwrap_or(since);
            now.saturating_sub(from).as_secs_f64()
        });
        if gap.is_some() {
            self.ended_gap_s = gap;
        }
        self.last = Some(now);
        gap
    }

    /// Flags the loss once no command came for the timeout (only once one
    /// has: before the controller is up there is nothing to miss); the
    /// silence's length when it just did.
    pub fn check(&mut self, now: Duration) -> Option<f64> {
        let l = self.last.filter(|_| self.lost_since.is_none())?;
        let silent = now.saturating_sub(l);
        (silent > self.timeout).then(|| {
            self.lost_since = Some(l);
            silent.as_secs_f64()
        })
    }

    /// The link's part of the diagnostics: level and message, if not fine.
    pub fn report(&mut self, now: Duration) -> Option<(DiagLevel, String)> {
        if let (Some(l), Some(_)) = (self.last, self.lost_since) {
            return Some((
                DiagLevel::Error,
                format!(
                    "commands stopped: none for {:.1} s, the last one in force",
                    now.saturating_sub(l).as_secs_f64()
                ),
            ));
        }
        self.ended_gap_s.take().map(|g| {
            (
                DiagLevel::Warn,
                format!("commands resumed after a {g:.2} s gap"),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let mut l = Latencies::default();
        assert_eq!(l.quantile(0.5), None);
        for us in 1..=100 {
            l.add(Duration::from_micros(us));
        }
        assert_eq!(l.quantile(0.5), Some(50));
        assert_eq!(l.quantile(0.99), Some(99));
        assert_eq!(l.quantile(1.0), Some(100));
        assert_eq!(l.quantile(0.0), Some(1));
    }
}
