//! The nodes' side of the safety guards (docs/safety.md): checks of
//! incoming samples the pure cores cannot make (quaternions, stamps),
//! rate-limited warnings, and the fault summary for `/diagnostics`.

use std::time::{Duration, Instant};
use wl_control::guard::Severity;
use wl_control::Faults;
use wl_msgs::diagnostic_msgs::DiagnosticStatus;
use wl_msgs::geometry_msgs::Quaternion;

/// A quaternion further than this from unit length is refused.
pub const QUATERNION_NORM_TOLERANCE: f64 = 0.01;

/// The grade of an orientation, or why it is refused (not finite, or not a
/// unit quaternion: a rotation cannot be read from it).
pub fn grade_checked(q: &Quaternion) -> Result<f64, String> {
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !n.is_finite() {
        return Err("orientation is not finite".into());
    }
    if (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(format!(
            "orientation is not a unit quaternion (norm {n:.4})"
        ));
    }
    let g = crate::convert::grade(q);
    if g.is_finite() {
        Ok(g)
    } else {
        Err("orientation gives no pitch".into())
    }
}

/// Stamps of one stream checked against the stream's own timeline: a stamp
/// that is not finite, goes back by more than `back_s` or jumps ahead by
/// more than `ahead_s` is refused; after `resync` refusals in a row the
/// new timeline is taken (a restarted publisher starts again at 0).
#[derive(Debug, Clone)]
pub struct StampCheck {
    last_s: Option<f64>,
    refused_in_row: u32,
    back_s: f64,
    ahead_s: f64,
    resync: u32,
}

impl StampCheck {
    /// A check with the given tolerances.
    pub fn new(back_s: f64, ahead_s: f64, resync: u32) -> Self {
        Self {
            last_s: None,
            refused_in_row: 0,
            back_s,
            ahead_s,
            resync,
        }
    }

    /// Accepts `stamp_s`, or says why not.
    pub fn check(&mut self, stamp_s: f64) -> Result<(), String> {
        if !stamp_s.is_finite() {
            return Err(format!("stamp {stamp_s} is not finite"));
        }
        let verdict = match self.last_s {
            Some(l) if stamp_s < l - self.back_s => Err(format!(
                "stamp {stamp_s:.3} s is from the past (last {l:.3} s)"
            )),
            Some(l) if stamp_s > l + self.ahead_s => Err(format!(
                "stamp {stamp_s:.3} s is from the future (last {l:.3} s)"
            )),
            _ => Ok(()),
        };
        match verdict {
            Ok(()) => {
                self.last_s = Some(self.last_s.map_or(stamp_s, |l| l.max(stamp_s)));
                self.refused_in_row = 0;
                Ok(())
            }
            Err(e) => {
                self.refused_in_row += 1;
                if self.refused_in_row >= self.resync {
                    self.last_s = Some(stamp_s);
                    self.refused_in_row = 0;
                    return Err(format!("{e}; taking the new timeline"));
                }
                Err(e)
            }
        }
    }
}

/// Logs a warning at most once per `every`, counting the ones it held back.
#[derive(Debug)]
pub struct Throttle {
    every: Duration,
    last: Option<Instant>,
    held: u64,
}

impl Throttle {
    /// At most one line per `every`.
    pub fn new(every: Duration) -> Self {
        Self {
            every,
            last: None,
            held: 0,
        }
    }

    /// The warning for a `/joint_states` sample the cores cannot take.
    pub fn warn_bad_joint_states(&mut self) {
        self.warn(&format!(
            "{} refused: a joint is missing, its arrays disagree or a value is not finite",
            wl_msgs::topics::JOINT_STATES.name
        ));
    }

    /// Warns `msg` unless one went out less than `every` ago.
    pub fn warn(&mut self, msg: &str) {
        let now = Instant::now();
        if self
            .last
            .is_some_and(|l| now.duration_since(l) < self.every)
        {
            self.held += 1;
            return;
        }
        if self.held > 0 {
            log::warn!("{msg} (and {} more since the last warning)", self.held);
        } else {
            log::warn!("{msg}");
        }
        self.held = 0;
        self.last = Some(now);
    }
}

/// `/diagnostics` level and message for the faults seen since the last
/// report (`extra` names other problems, e.g. refused samples).
pub fn fault_report(faults: Faults, extra: Option<&str>) -> (u8, String) {
    let names: Vec<&str> = faults.iter().map(|f| f.name()).collect();
    let level = match faults.severity() {
        Some(Severity::Error) => DiagnosticStatus::ERROR,
        Some(Severity::Warn) => DiagnosticStatus::WARN,
        None if extra.is_some() => DiagnosticStatus::WARN,
        None => DiagnosticStatus::OK,
    };
    let mut msg = names.join(", ");
    if let Some(e) = extra {
        if !msg.is_empty() {
            msg.push_str("; ");
        }
        msg.push_str(e);
    }
    if msg.is_empty() {
        msg = "running".into();
    }
    (level, msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wl_control::Fault;

    #[test]
    fn non_unit_and_non_finite_quaternions_are_refused() {
        let q = crate::convert::orientation(0.1, 0.3);
        assert!((grade_checked(&q).expect("unit") - 0.1).abs() < 1e-12);
        let scaled = Quaternion {
            x: 2.0 * q.x,
            y: 2.0 * q.y,
            z: 2.0 * q.z,
            w: 2.0 * q.w,
        };
        assert!(grade_checked(&scaled).expect_err("norm 2").contains("unit"));
        assert!(grade_checked(&Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0
        })
        .is_err());
        let nan = Quaternion { w: f64::NAN, ..q };
        assert!(grade_checked(&nan).is_err());
    }

    #[test]
    fn stamps_from_the_past_or_future_are_refused_then_resynced() {
        let mut c = StampCheck::new(0.5, 10.0, 3);
        assert!(c.check(1.0).is_ok());
        assert!(c.check(1.01).is_ok());
        assert!(c.check(f64::NAN).is_err());
        assert!(c.check(1e9).expect_err("future").contains("future"));
        assert!(c.check(-5.0).expect_err("past").contains("past"));
        assert!(c.check(1.02).is_ok(), "the timeline holds");
        // A restarted publisher: three refusals, then its timeline.
        assert!(c.check(0.0).is_err());
        assert!(c.check(0.01).is_err());
        assert!(c.check(0.02).expect_err("resync").contains("new timeline"));
        assert!(c.check(0.03).is_ok());
    }

    #[test]
    fn the_report_is_as_bad_as_the_worst_fault() {
        let mut f = Faults::default();
        assert_eq!(
            fault_report(f, None),
            (DiagnosticStatus::OK, "running".into())
        );
        f.set(Fault::SetpointRejected, true);
        assert_eq!(fault_report(f, None).0, DiagnosticStatus::WARN);
        f.set(Fault::Deadman, true);
        let (level, msg) = fault_report(f, Some("2 bad samples"));
        assert_eq!(level, DiagnosticStatus::ERROR);
        assert_eq!(msg, "setpoint_rejected, deadman; 2 bad samples");
    }
}
