//! `geometry_msgs`: positions, orientations, velocities and accelerations.
//!
//! The 6x6 covariances (`float64[36]`) are fixed CDR arrays: 36 doubles with
//! no length in front. serde implements arrays only up to 32 elements, so
//! they go through `serde_big_array::BigArray`, which serializes them as a
//! serde tuple; cdr-encoding writes tuples without a length, exactly like a
//! fixed IDL array. Row-major, axes (x, y, z, rot x, rot y, rot z).

use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use crate::ros_type;
use crate::std_msgs::Header;
use wl_attitude::Rotation;

/// A row-major 6x6 covariance, as in `PoseWithCovariance.covariance`.
pub type Covariance6 = [f64; 36];

/// `geometry_msgs/msg/Vector3`: a free vector (velocity, acceleration, …).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}
ros_type!(Vector3, "geometry_msgs", "Vector3");

impl Vector3 {
    /// From components.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }
}

/// `geometry_msgs/msg/Point`: a position.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x coordinate.
    pub x: f64,
    /// y coordinate.
    pub y: f64,
    /// z coordinate.
    pub z: f64,
}
ros_type!(Point, "geometry_msgs", "Point");

impl Point {
    /// From coordinates.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }
}

/// `geometry_msgs/msg/Quaternion`: an orientation.
///
/// `Default` is the identity (`w = 1`), as the `.msg` default values say;
/// an all-zero quaternion is not a rotation and makes RViz and tf2 complain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x of the vector part.
    pub x: f64,
    /// y of the vector part.
    pub y: f64,
    /// z of the vector part.
    pub z: f64,
    /// Scalar part.
    pub w: f64,
}
ros_type!(Quaternion, "geometry_msgs", "Quaternion");

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// From roll (about x), pitch (about y) and yaw (about z) in radians,
    /// applied in the ROS/tf2 convention: `q = yaw(z) * pitch(y) * roll(x)`,
    /// the same as `tf2::Quaternion::setRPY` ([`Rotation::from_rpy`]: the
    /// batch simulator computes through the same formulas).
    pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Self {
        Rotation::from_rpy(roll, pitch, yaw).into()
    }

    /// Roll, pitch and yaw in radians (inverse of [`Self::from_rpy`]; pitch
    /// in `[-pi/2, pi/2]`). Works on non-unit quaternions too
    /// ([`Rotation::to_rpy`]).
    pub fn to_rpy(&self) -> (f64, f64, f64) {
        Rotation::from(*self).to_rpy()
    }

    /// Pitch (right-handed rotation about y) in radians, in `[-pi/2, pi/2]`.
    /// In REP 103 axes (x forward, z up) a nose-up attitude is a *negative*
    /// pitch: the loader on a climb of grade θ has pitch −θ (the interop
    /// suite checks `/imu` against the terrain this way).
    ///
    /// Divides by the squared norm, so a slightly non-unit quaternion (as
    /// from a filter) still gives the right angle, and clamps so rounding
    /// near +-90 degrees cannot produce NaN. A zero quaternion gives 0
    /// ([`Rotation::pitch`]).
    pub fn pitch(&self) -> f64 {
        Rotation::from(*self).pitch()
    }
}

impl From<Rotation> for Quaternion {
    fn from(r: Rotation) -> Self {
        let Rotation { x, y, z, w } = r;
        Self { x, y, z, w }
    }
}

impl From<Quaternion> for Rotation {
    fn from(q: Quaternion) -> Self {
        let Quaternion { x, y, z, w } = q;
        Self { x, y, z, w }
    }
}

/// `geometry_msgs/msg/Pose`: position and orientation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position.
    pub position: Point,
    /// Orientation (identity by default).
    pub orientation: Quaternion,
}
ros_type!(Pose, "geometry_msgs", "Pose");

/// `geometry_msgs/msg/PoseStamped`: a pose with time and frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Time and frame of the pose.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}
ros_type!(PoseStamped, "geometry_msgs", "PoseStamped");

/// `geometry_msgs/msg/PoseWithCovariance`: a pose estimate and its
/// uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6x6 covariance (x, y, z, rot x, rot y, rot z).
    #[serde(with = "BigArray")]
    pub covariance: Covariance6,
}
ros_type!(PoseWithCovariance, "geometry_msgs", "PoseWithCovariance");

impl Default for PoseWithCovariance {
    fn default() -> Self {
        Self {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

/// `geometry_msgs/msg/Twist`: linear and angular velocity.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}
ros_type!(Twist, "geometry_msgs", "Twist");

/// `geometry_msgs/msg/TwistStamped`: a velocity with time and frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistStamped {
    /// Time and frame of the velocity.
    pub header: Header,
    /// The velocity.
    pub twist: Twist,
}
ros_type!(TwistStamped, "geometry_msgs", "TwistStamped");

/// `geometry_msgs/msg/TwistWithCovariance`: a velocity estimate and its
/// uncertainty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The velocity.
    pub twist: Twist,
    /// Row-major 6x6 covariance (x, y, z, rot x, rot y, rot z).
    #[serde(with = "BigArray")]
    pub covariance: Covariance6,
}
ros_type!(TwistWithCovariance, "geometry_msgs", "TwistWithCovariance");

impl Default for TwistWithCovariance {
    fn default() -> Self {
        Self {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

/// `geometry_msgs/msg/Accel`: linear and angular acceleration.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Accel {
    /// Linear acceleration, m/s².
    pub linear: Vector3,
    /// Angular acceleration, rad/s².
    pub angular: Vector3,
}
ros_type!(Accel, "geometry_msgs", "Accel");

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, FRAC_PI_4};

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn defaults_are_identity_orientation() {
        assert_eq!(Quaternion::default(), Quaternion::IDENTITY);
        assert_eq!(Pose::default().orientation.w, 1.0);
        assert_eq!(PoseWithCovariance::default().covariance, [0.0; 36]);
    }

    #[test]
    fn from_rpy_known_values() {
        let q = Quaternion::from_rpy(0.0, 0.0, 0.0);
        assert_eq!(q, Quaternion::IDENTITY);
        // Pure pitch of 90 degrees: rotation about y by pi/2.
        let q = Quaternion::from_rpy(0.0, FRAC_PI_2, 0.0);
        assert!(close(q.x, 0.0) && close(q.y, FRAC_1_SQRT_2));
        assert!(close(q.z, 0.0) && close(q.w, FRAC_1_SQRT_2));
        // Pure yaw: rotation about z.
        let q = Quaternion::from_rpy(0.0, 0.0, FRAC_PI_2);
        assert!(close(q.z, FRAC_1_SQRT_2) && close(q.w, FRAC_1_SQRT_2));
        // Pure roll: rotation about x.
        let q = Quaternion::from_rpy(FRAC_PI_2, 0.0, 0.0);
        assert!(close(q.x, FRAC_1_SQRT_2) && close(q.w, FRAC_1_SQRT_2));
        // Same as the sample in the CDR vectors: pitch 0.4 rad.
        let q = Quaternion::from_rpy(0.0, 0.4, 0.0);
        assert!(close(q.y, 0.2f64.sin()) && close(q.w, 0.2f64.cos()));
        // Independent reference: scipy 1.17.1,
        // Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_quat() (extrinsic
        // x, y, z is tf2's RPY convention).
        let q = Quaternion::from_rpy(0.1, 0.2, 0.3);
        assert!(close(q.x, 0.034_270_798_550_482_096), "{q:?}");
        assert!(close(q.y, 0.106_020_511_061_795_62), "{q:?}");
        assert!(close(q.z, 0.143_572_175_027_391_9), "{q:?}");
        assert!(close(q.w, 0.983_347_443_256_355_8), "{q:?}");
    }

    #[test]
    fn rpy_round_trip() {
        for &(r, p, y) in &[
            (0.0, 0.0, 0.0),
            (0.1, 0.2, 0.3),
            (-0.7, 0.35, 2.9),
            (1.2, -1.1, -3.0),
            (0.0, -FRAC_PI_4, 0.0),
        ] {
            let q = Quaternion::from_rpy(r, p, y);
            let (r2, p2, y2) = q.to_rpy();
            assert!(close(r, r2) && close(p, p2) && close(y, y2), "{r} {p} {y}");
            assert!(close(q.pitch(), p));
        }
    }

    #[test]
    fn pitch_is_robust() {
        // Gimbal lock: no NaN.
        let q = Quaternion::from_rpy(0.3, FRAC_PI_2, -0.2);
        assert!((q.pitch() - FRAC_PI_2).abs() < 1e-7);
        // Non-unit quaternion, same direction.
        let q = Quaternion::from_rpy(0.1, -0.5, 1.0);
        let scaled = Quaternion {
            x: q.x * 1.01,
            y: q.y * 1.01,
            z: q.z * 1.01,
            w: q.w * 1.01,
        };
        assert!(close(scaled.pitch(), -0.5));
        // Non-unit input, reference from scipy 1.17.1:
        // Rotation.from_quat([0.1, 0.2, 0.3, 0.9]).as_euler("xyz").
        let (r, p, y) = Quaternion {
            x: 0.1,
            y: 0.2,
            z: 0.3,
            w: 0.9,
        }
        .to_rpy();
        assert!(close(r, 0.339_292_614_454_044_7), "{r}");
        assert!(close(p, 0.321_288_589_264_810_3), "{p}");
        assert!(close(y, 0.698_999_614_039_001_1), "{y}");
        let zero = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
        assert_eq!(zero.pitch(), 0.0);
    }
}
