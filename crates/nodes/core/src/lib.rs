//! The logic of the four wheel-loader nodes as sans-I/O state machines.
//!
//! Each node is a core ([`controller::ControllerCore`],
//! [`plant::PlantCore`], [`optimizer::OptimizerCore`],
//! [`pitch::PitchCore`]): events go in (`on_state`, `on_imu`,
//! `on_cmd_vel`, `on_tick`, …) with the time they happen at passed in, and
//! what the node has to say comes out of its [`Outbox`] (messages to
//! publish, log records, diagnostics). The DDS shells in the node crates
//! only decode, call the core, encode and publish; a test drives a core on
//! virtual time and runs in milliseconds (tests/node_cores.rs).
//!
//! No DDS, async runtime, clock or I/O crate is a dependency
//! (`scripts/test.sh` checks it). Two times reach a core, both passed in:
//! - [`Stamp`]: the plant's simulated time as it travels in a message
//!   header, an integer nanosecond count. A command answers a state when
//!   their stamps are equal, not when two floats are close.
//! - `now: Duration`: the node's monotonic wall time since it started (the
//!   shell's clock adapter reads it), for watchdogs, latencies and the rate
//!   limit of repeated warnings.

#![deny(missing_docs)]

pub mod composed;
pub mod controller;
pub mod link;
pub mod lockstep;
pub mod optimizer;
pub mod pitch;
pub mod plant;
pub mod report;
pub mod source;

pub use lockstep::{LockstepSetpoint, PairedOperator, RunConfig};
pub use report::{fault_report, DiagLevel, Diagnostic, LogLevel, Outbox, Throttle};
pub use source::{Locks, SourceLock};

use std::time::Duration;

/// A message stamp: nanoseconds of the plant's simulated time, exactly as
/// `builtin_interfaces/Time` carries it (`sec × 10⁹ + nanosec`). Equality
/// is the identity of a state: the command for a state carries its stamp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Stamp(pub i64);

impl Stamp {
    const NS: i64 = 1_000_000_000;

    /// The stamp of simulated seconds, to the nearest nanosecond as
    /// `wl_msgs` rounds them into a header (`sec` floored, then the
    /// fraction scaled: exact at every time an `i32` second holds).
    /// NaN is 0; out-of-range values saturate.
    pub fn from_secs(t_s: f64) -> Self {
        if !t_s.is_finite() {
            return if t_s > 0.0 {
                Self(i64::MAX)
            } else if t_s < 0.0 {
                Self(i64::MIN)
            } else {
                Self(0)
            };
        }
        let whole = t_s.floor();
        let nanos = ((t_s - whole) * 1e9).round();
        Self(
            (whole as i64)
                .saturating_mul(Self::NS)
                .saturating_add(nanos as i64),
        )
    }

    /// Seconds, computed as `wl_msgs::builtin_interfaces::Time::as_secs_f64`
    /// does (whole seconds plus the nanosecond fraction), so a core reads the
    /// same float a node reading the header would.
    pub fn secs(self) -> f64 {
        let sec = self.0.div_euclid(Self::NS);
        let ns = self.0.rem_euclid(Self::NS);
        sec as f64 + ns as f64 / 1e9
    }
}

/// Who sent a message: the DDS writer's GUID (16 bytes) when the transport
/// names it (`None`: passed in memory). Each input is locked onto one
/// writer ([`source::SourceLock`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct SourceId(pub Option<[u8; 16]>);

/// The receipt of one message: when (the node's monotonic time) and from whom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Rx {
    /// The node's monotonic time at receipt.
    pub now: Duration,
    /// The writer that sent it.
    pub source: SourceId,
}

impl Rx {
    /// Received at `now` from an unnamed writer.
    pub fn at(now: Duration) -> Self {
        Self {
            now,
            source: SourceId::default(),
        }
    }
}

/// A drive command as it travels on `/power_optimizer/command` and
/// `/cruise_controller/command`: the stamp of the state it answers, the pump
/// stroke, the engine speed and the service brake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveCommand {
    /// The stamp of the state it answers.
    pub stamp: Stamp,
    /// Pump stroke (−1..1).
    pub stroke: f64,
    /// Engine speed setpoint.
    pub engine_speed_rad_s: f64,
    /// Service-brake torque, all four wheels together (0: released; the
    /// optimiser's command never brakes).
    pub service_brake_nm: f64,
}

/// The operator's input as it travels on `/cmd_vel`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// `linear.x`: the speed setpoint.
    pub speed_mps: f64,
    /// `angular.z`: the yaw rate (steers the articulation).
    pub yaw_rate_rad_s: f64,
}

/// A decoded `/joint_states` sample: its stamp and what the controllers
/// read from it (`None`: a joint missing, arrays that disagree, a value not
/// finite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSample {
    /// The header's stamp.
    pub stamp: Stamp,
    /// The plant values; `pitch_rad`, `distance_m` and `imu_age_s` are
    /// filled in by the core, which attaches the setpoint.
    pub input: Option<wl_sim::PlantReading>,
}

/// Whether a state's values are ones the machine can hold
/// (`machine.limits.*`): a wheel-motor speed, engine speed or pressure
/// beyond them is a broken sensor or a forgery, and is refused.
pub fn check_physical(s: &StateSample, l: &wl_params::StateLimits) -> Result<(), String> {
    let Some(u) = &s.input else { return Ok(()) };
    let e = u.engine_speed_rad_s;
    if e.abs() > l.engine_speed_max_rad_s {
        return Err(format!(
            "engine speed {e:.4e} rad/s is beyond the machine's ±{:.1} rad/s (machine.limits.engine_speed_max_rpm)",
            l.engine_speed_max_rad_s
        ));
    }
    if let Some(w) = u
        .motor_speed_rad_s
        .iter()
        .find(|w| w.abs() > l.motor_speed_max_rad_s)
    {
        return Err(format!(
            "wheel-motor speed {w:.4e} rad/s is beyond the machine's ±{:.1} rad/s (machine.limits.motor_speed_max_rpm)",
            l.motor_speed_max_rad_s
        ));
    }
    if u.dp_pa.abs() > l.dp_max_pa {
        return Err(format!(
            "pressure difference {:.4e} Pa is beyond the machine's ±{:.3e} Pa (machine.limits.dp_max_bar)",
            u.dp_pa, l.dp_max_pa
        ));
    }
    Ok(())
}

/// Refusal margins of a stream's stamps (a value, so they can become parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampMargins {
    /// A stamp further back than this from the newest is refused.
    pub back_s: f64,
    /// A stamp further ahead than this from the newest is refused.
    pub ahead_s: f64,
    /// After this many refusals in a row the new timeline is taken (a
    /// restarted publisher starts again at 0).
    pub resync: u32,
}

impl Default for StampMargins {
    fn default() -> Self {
        Self {
            back_s: 1.0,
            ahead_s: 10.0,
            resync: 50,
        }
    }
}

/// Stamps of one stream checked against the stream's own timeline: a stamp
/// that goes back by more than `back_s` or jumps ahead by more than
/// `ahead_s` is refused; after `resync` refusals in a row the new timeline
/// is taken.
#[derive(Debug, Clone)]
pub struct StampCheck {
    last: Option<Stamp>,
    refused_in_row: u32,
    margins: StampMargins,
}

impl StampCheck {
    /// A check with the given margins.
    pub fn new(margins: StampMargins) -> Self {
        Self {
            last: None,
            refused_in_row: 0,
            margins,
        }
    }

    /// The newest stamp accepted.
    pub fn last(&self) -> Option<Stamp> {
        self.last
    }

    /// Accepts `stamp`, or says why not.
    pub fn check(&mut self, stamp: Stamp) -> Result<(), String> {
        let m = self.margins;
        let (t, back, ahead) = (stamp.secs(), m.back_s, m.ahead_s);
        let verdict = match self.last.map(Stamp::secs) {
            Some(l) if t < l - back => {
                Err(format!("stamp {t:.3} s is from the past (last {l:.3} s)"))
            }
            Some(l) if t > l + ahead => {
                Err(format!("stamp {t:.3} s is from the future (last {l:.3} s)"))
            }
            _ => Ok(()),
        };
        match verdict {
            Ok(()) => {
                self.last = Some(self.last.map_or(stamp, |l| l.max(stamp)));
                self.refused_in_row = 0;
                Ok(())
            }
            Err(e) => {
                self.refused_in_row += 1;
                if self.refused_in_row >= m.resync {
                    self.last = Some(stamp);
                    self.refused_in_row = 0;
                    return Err(format!("{e}; taking the new timeline"));
                }
                Err(e)
            }
        }
    }
}

/// A bounded FIFO: the oldest falls out when a push exceeds `cap` (and is
/// returned, so the caller can count it).
#[derive(Debug, Clone)]
pub struct Recent<T> {
    items: std::collections::VecDeque<T>,
    cap: usize,
}

impl<T> Recent<T> {
    /// Empty, holding at most `cap`.
    pub fn new(cap: usize) -> Self {
        Self {
            items: std::collections::VecDeque::with_capacity(cap + 1),
            cap,
        }
    }

    /// Appends; the item pushed out, if one was.
    pub fn push(&mut self, t: T) -> Option<T> {
        self.items.push_back(t);
        if self.items.len() > self.cap {
            self.items.pop_front()
        } else {
            None
        }
    }

    /// The items, oldest first.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &T> {
        self.items.iter()
    }

    /// The oldest.
    pub fn front(&self) -> Option<&T> {
        self.items.front()
    }

    /// The newest.
    pub fn back(&self) -> Option<&T> {
        self.items.back()
    }

    /// Removes the oldest.
    pub fn pop_front(&mut self) -> Option<T> {
        self.items.pop_front()
    }

    /// Removes them all.
    pub fn clear(&mut self) {
        self.items.clear();
    }

    /// How many.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// None held.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_round_as_the_message_header_does() {
        for t in [
            0.0,
            0.01,
            0.123_456_789_4,
            59.99,
            60.0,
            -0.25,
            1_234.000_000_000_6,
        ] {
            let s = Stamp::from_secs(t);
            let whole = t.floor();
            let ns = ((t - whole) * 1e9).round() as i64;
            assert_eq!(s.0, whole as i64 * 1_000_000_000 + ns, "{t}");
            assert!((s.secs() - t).abs() < 1e-9, "{t}");
        }
        assert_eq!(Stamp::from_secs(-0.25).0, -250_000_000);
        assert_eq!(Stamp::from_secs(f64::NAN), Stamp(0));
        // The identity of a state survives the float round trip.
        for k in 0..10_000u32 {
            let t = f64::from(k) * 0.01;
            assert_eq!(
                Stamp::from_secs(Stamp::from_secs(t).secs()),
                Stamp::from_secs(t)
            );
        }
    }

    #[test]
    fn stamps_from_the_past_or_future_are_refused_then_resynced() {
        let s = Stamp::from_secs;
        let mut c = StampCheck::new(StampMargins {
            back_s: 0.5,
            ahead_s: 10.0,
            resync: 3,
        });
        assert!(c.check(s(1.0)).is_ok());
        assert!(c.check(s(1.01)).is_ok());
        assert!(c.check(s(1e6)).expect_err("future").contains("future"));
        assert!(c.check(s(-5.0)).expect_err("past").contains("past"));
        assert!(c.check(s(1.02)).is_ok(), "the timeline holds");
        // A restarted publisher: three refusals, then its timeline.
        assert!(c.check(s(0.0)).is_err());
        assert!(c.check(s(0.01)).is_err());
        assert!(c
            .check(s(0.02))
            .expect_err("resync")
            .contains("new timeline"));
        assert!(c.check(s(0.03)).is_ok());
        assert_eq!(c.last(), Some(s(0.03)));
    }

    #[test]
    fn recent_keeps_the_newest() {
        let mut r = Recent::new(2);
        assert_eq!(r.push(1), None);
        assert_eq!(r.push(2), None);
        assert_eq!(r.push(3), Some(1));
        assert_eq!(r.iter().copied().collect::<Vec<_>>(), vec![2, 3]);
    }
}
