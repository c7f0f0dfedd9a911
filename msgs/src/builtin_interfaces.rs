//! `builtin_interfaces`: the wire forms of time stamps and durations.
//!
//! `ros2_client::builtin_interfaces` has `Time` and `Duration` too, and they
//! serialize to the same 8 bytes. They are defined again here because
//! ros2-client's `Time` is an `i64` nanosecond count with the wire fields
//! hidden behind a private serde proxy, and its `Duration` keeps `sec` and
//! `nanosec` private and derives neither `PartialEq` nor `Copy`. Our messages
//! need the `.msg` field names (`stamp.sec`, `stamp.nanosec`), value equality
//! for tests, and `Default` for `..Default::default()`. `From` conversions to
//! and from the ros2-client types (and `ROSTime`) are provided, so either can
//! be used at the edges.

use serde::{Deserialize, Serialize};

use crate::ros_type;

const NANOS_PER_SEC: i64 = 1_000_000_000;

/// A seconds value that does not fit `int32 sec` (or is NaN).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeRangeError {
    /// The rejected value in seconds.
    pub secs: f64,
}

impl std::fmt::Display for TimeRangeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} s is not representable as int32 seconds + uint32 nanoseconds",
            self.secs
        )
    }
}

impl std::error::Error for TimeRangeError {}

/// Splits seconds into ROS form: whole seconds rounded toward minus infinity
/// and a non-negative nanosecond part in `[0, 1e9)`, so -1.5 s is
/// `(-2, 500_000_000)` as rclcpp does. Rounds to the nearest nanosecond.
fn split_secs_f64(secs: f64) -> Result<(i32, u32), TimeRangeError> {
    if !secs.is_finite() {
        return Err(TimeRangeError { secs });
    }
    let mut whole = secs.floor();
    // Exact (or off by < 1e-16 s) for every value that fits an i32: taking
    // the fraction before scaling keeps nanosecond resolution, where
    // `secs * 1e9` would already be rounded to ~256 ns at epoch-sized times.
    let mut nanos = ((secs - whole) * 1e9).round();
    if nanos >= 1e9 {
        // e.g. 0.9999999999 s rounds up into the next second.
        whole += 1.0;
        nanos -= 1e9;
    }
    if whole < f64::from(i32::MIN) || whole > f64::from(i32::MAX) {
        return Err(TimeRangeError { secs });
    }
    Ok((whole as i32, nanos as u32))
}

/// Splits a nanosecond count into ROS form, saturating at the `int32`
/// seconds range.
fn split_nanos(nanos: i64) -> (i32, u32) {
    let sec = nanos.div_euclid(NANOS_PER_SEC);
    let nanosec = nanos.rem_euclid(NANOS_PER_SEC) as u32;
    if sec > i64::from(i32::MAX) {
        (i32::MAX, 999_999_999)
    } else if sec < i64::from(i32::MIN) {
        (i32::MIN, 0)
    } else {
        (sec as i32, nanosec)
    }
}

/// The constructors and conversions Time and Duration share (same fields,
/// same arithmetic).
macro_rules! sec_nanosec_impl {
    ($ty:ident) => {
        impl $ty {
            /// Zero seconds.
            pub const ZERO: Self = Self { sec: 0, nanosec: 0 };
            /// The largest value: `i32::MAX` s + 999 999 999 ns.
            pub const MAX: Self = Self {
                sec: i32::MAX,
                nanosec: 999_999_999,
            };
            /// The smallest value: `i32::MIN` s.
            pub const MIN: Self = Self {
                sec: i32::MIN,
                nanosec: 0,
            };

            /// From the two wire fields as they are (no normalisation).
            pub const fn new(sec: i32, nanosec: u32) -> Self {
                Self { sec, nanosec }
            }

            /// From seconds, to the nearest nanosecond, with `sec` floored
            /// and `nanosec` in `[0, 1e9)` (so -0.25 s is `sec = -1,
            /// nanosec = 750_000_000`). Fails on NaN, infinities and values
            /// outside the `int32` seconds range.
            pub fn try_from_secs_f64(secs: f64) -> Result<Self, TimeRangeError> {
                split_secs_f64(secs).map(|(sec, nanosec)| Self { sec, nanosec })
            }

            /// Like [`Self::try_from_secs_f64`], but saturates at
            /// [`Self::MIN`] / [`Self::MAX`] and maps NaN to [`Self::ZERO`],
            /// for callers that cannot do anything better with an error.
            pub fn from_secs_f64(secs: f64) -> Self {
                match split_secs_f64(secs) {
                    Ok((sec, nanosec)) => Self { sec, nanosec },
                    Err(_) if secs.is_nan() => Self::ZERO,
                    Err(_) if secs > 0.0 => Self::MAX,
                    Err(_) => Self::MIN,
                }
            }

            /// Seconds as `f64` (exact to ~0.2 µs at present-day epoch
            /// times, the resolution of an `f64` there).
            pub fn as_secs_f64(&self) -> f64 {
                f64::from(self.sec) + f64::from(self.nanosec) / 1e9
            }

            /// From a signed nanosecond count, saturating at the `int32`
            /// seconds range.
            pub fn from_nanos(nanos: i64) -> Self {
                let (sec, nanosec) = split_nanos(nanos);
                Self { sec, nanosec }
            }

            /// As a signed nanosecond count. Never overflows, even for an
            /// un-normalised `nanosec`.
            pub fn to_nanos(&self) -> i64 {
                i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec)
            }
        }
    };
}

/// `builtin_interfaces/msg/Time`: a point in time (Unix epoch, or simulation
/// time when `use_sim_time` is set).
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Time {
    /// Seconds; floored, so negative for times before the epoch.
    pub sec: i32,
    /// Nanoseconds past `sec`, in `[0, 1e9)`.
    pub nanosec: u32,
}
sec_nanosec_impl!(Time);
ros_type!(Time, "builtin_interfaces", "Time");

/// `builtin_interfaces/msg/Duration`: a signed time span.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Duration {
    /// Seconds; floored, so -0.25 s has `sec = -1`.
    pub sec: i32,
    /// Nanoseconds past `sec`, in `[0, 1e9)`.
    pub nanosec: u32,
}
sec_nanosec_impl!(Duration);
ros_type!(Duration, "builtin_interfaces", "Duration");

impl From<ros2_client::builtin_interfaces::Time> for Time {
    fn from(t: ros2_client::builtin_interfaces::Time) -> Self {
        Self::from_nanos(t.to_nanos())
    }
}

impl From<Time> for ros2_client::builtin_interfaces::Time {
    fn from(t: Time) -> Self {
        Self::from_nanos(t.to_nanos())
    }
}

impl From<ros2_client::ROSTime> for Time {
    fn from(t: ros2_client::ROSTime) -> Self {
        Self::from_nanos(t.to_nanos())
    }
}

impl From<Time> for ros2_client::ROSTime {
    fn from(t: Time) -> Self {
        Self::from_nanos(t.to_nanos())
    }
}

impl From<ros2_client::builtin_interfaces::Duration> for Duration {
    fn from(d: ros2_client::builtin_interfaces::Duration) -> Self {
        Self::from_nanos(d.to_nanos())
    }
}

impl From<Duration> for ros2_client::builtin_interfaces::Duration {
    fn from(d: Duration) -> Self {
        Self::from_nanos(d.to_nanos())
    }
}

impl From<std::time::Duration> for Duration {
    /// Saturates at [`Duration::MAX`] (about 68 years).
    fn from(d: std::time::Duration) -> Self {
        Self::from_nanos(i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_secs_positive_and_negative() {
        assert_eq!(Time::try_from_secs_f64(0.0), Ok(Time::new(0, 0)));
        assert_eq!(Time::try_from_secs_f64(-0.0), Ok(Time::new(0, 0)));
        assert_eq!(Time::try_from_secs_f64(1.5), Ok(Time::new(1, 500_000_000)));
        assert_eq!(
            Time::try_from_secs_f64(-1.5),
            Ok(Time::new(-2, 500_000_000))
        );
        assert_eq!(
            Time::try_from_secs_f64(-0.25),
            Ok(Time::new(-1, 750_000_000))
        );
        assert_eq!(Time::try_from_secs_f64(-1.0), Ok(Time::new(-1, 0)));
        assert_eq!(
            Time::try_from_secs_f64(-1e-9),
            Ok(Time::new(-1, 999_999_999))
        );
    }

    #[test]
    fn from_secs_rounds_to_nearest_nanosecond() {
        // 0.1 is 0.1000000000000000055…: nearest ns is 100_000_000.
        assert_eq!(Time::try_from_secs_f64(0.1), Ok(Time::new(0, 100_000_000)));
        // Truncation would give 299_999_999 here (0.3 is 0.29999999999999998…).
        assert_eq!(Time::try_from_secs_f64(2.3), Ok(Time::new(2, 300_000_000)));
        assert_eq!(Time::try_from_secs_f64(1.0000000004), Ok(Time::new(1, 0)));
        assert_eq!(Time::try_from_secs_f64(1.0000000006), Ok(Time::new(1, 1)));
        // Rounding up carries into the seconds, never nanosec == 1e9.
        assert_eq!(Time::try_from_secs_f64(0.9999999999), Ok(Time::new(1, 0)));
        assert_eq!(Time::try_from_secs_f64(-0.0000000001), Ok(Time::new(0, 0)));
        assert_eq!(Time::try_from_secs_f64(-2.9999999999), Ok(Time::new(-3, 0)));
        // Epoch-sized times keep their sub-microsecond part.
        let t = Time::try_from_secs_f64(1_700_000_000.25);
        assert_eq!(t, Ok(Time::new(1_700_000_000, 250_000_000)));
    }

    #[test]
    fn from_secs_range() {
        let max = f64::from(i32::MAX);
        let min = f64::from(i32::MIN);
        assert_eq!(Time::try_from_secs_f64(max), Ok(Time::new(i32::MAX, 0)));
        assert_eq!(Time::try_from_secs_f64(min), Ok(Time::new(i32::MIN, 0)));
        assert!(Time::try_from_secs_f64(max + 1.0).is_err());
        assert!(Time::try_from_secs_f64(min - 1e-6).is_err());
        assert!(Time::try_from_secs_f64(f64::NAN).is_err());
        assert!(Time::try_from_secs_f64(f64::INFINITY).is_err());
        assert_eq!(Time::from_secs_f64(1e12), Time::MAX);
        assert_eq!(Time::from_secs_f64(f64::NEG_INFINITY), Time::MIN);
        assert_eq!(Time::from_secs_f64(f64::NAN), Time::ZERO);
        assert_eq!(Time::from_secs_f64(-1.5), Time::new(-2, 500_000_000));
        let err = Time::try_from_secs_f64(1e10).err().map(|e| e.to_string());
        assert!(err.is_some_and(|e| e.contains("10000000000")));
    }

    #[test]
    fn secs_round_trip() {
        for secs in [0.0, 1e-9, 0.5, 12.25, -0.001, -7.75, 123_456.789_012_345] {
            let back = Time::from_secs_f64(secs).as_secs_f64();
            assert!((back - secs).abs() < 1e-9, "{secs} -> {back}");
            let back = Duration::from_secs_f64(secs).as_secs_f64();
            assert!((back - secs).abs() < 1e-9, "{secs} -> {back}");
        }
    }

    #[test]
    fn nanos_conversions() {
        assert_eq!(Time::from_nanos(-1), Time::new(-1, 999_999_999));
        assert_eq!(Time::from_nanos(-1_500_000_000), Time::new(-2, 500_000_000));
        assert_eq!(Time::from_nanos(2_000_000_001), Time::new(2, 1));
        assert_eq!(Time::from_nanos(i64::MAX), Time::MAX);
        assert_eq!(Time::from_nanos(i64::MIN), Time::MIN);
        for n in [
            0,
            1,
            -1,
            999_999_999,
            -1_000_000_000,
            1_700_000_000_123_456_789,
        ] {
            assert_eq!(Time::from_nanos(n).to_nanos(), n);
            assert_eq!(Duration::from_nanos(n).to_nanos(), n);
        }
        assert_eq!(Time::new(0, 3_000_000_000).to_nanos(), 3_000_000_000);
    }

    #[test]
    fn ros2_client_conversions() {
        for n in [0, 1, -1, -1_500_000_000, 1_700_000_000_123_456_789] {
            let ours = Time::from_nanos(n);
            let theirs: ros2_client::builtin_interfaces::Time = ours.into();
            assert_eq!(theirs.to_nanos(), n);
            assert_eq!(Time::from(theirs), ours);
            let ros: ros2_client::ROSTime = ours.into();
            assert_eq!(Time::from(ros), ours);

            let d = Duration::from_nanos(n);
            let theirs: ros2_client::builtin_interfaces::Duration = d.into();
            assert_eq!(Duration::from(theirs), d);
        }
        let d = Duration::from(std::time::Duration::from_millis(1_250));
        assert_eq!(d, Duration::new(1, 250_000_000));
        assert_eq!(Duration::from(std::time::Duration::MAX), Duration::MAX);
    }
}
