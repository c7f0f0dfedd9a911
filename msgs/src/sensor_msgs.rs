//! `sensor_msgs`: inertial measurements and joint states.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{Quaternion, Vector3};
use crate::ros_type;
use crate::std_msgs::Header;

/// `sensor_msgs/msg/Imu`: orientation, angular velocity and linear
/// acceleration, each with a row-major 3x3 covariance (`float64[9]`, a
/// fixed CDR array: no length on the wire).
///
/// By ROS convention a covariance of all zeros means "unknown", and a first
/// element of -1 means "this quantity is not provided".
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    /// Time and frame (the IMU's mounting frame).
    pub header: Header,
    /// Orientation estimate.
    pub orientation: Quaternion,
    /// Covariance of `orientation` about x, y, z.
    pub orientation_covariance: [f64; 9],
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3,
    /// Covariance of `angular_velocity`.
    pub angular_velocity_covariance: [f64; 9],
    /// Linear acceleration, m/s², gravity included.
    pub linear_acceleration: Vector3,
    /// Covariance of `linear_acceleration`.
    pub linear_acceleration_covariance: [f64; 9],
}
ros_type!(Imu, "sensor_msgs", "Imu");

impl Imu {
    /// The covariance value that marks a quantity as not provided.
    pub const NOT_PROVIDED: [f64; 9] = [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
}

/// `sensor_msgs/msg/JointState`: positions, velocities and efforts of named
/// joints. The four arrays are parallel; any of the last three may be empty
/// when not measured.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Time of the measurement (the frame is usually empty).
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions, rad or m.
    pub position: Vec<f64>,
    /// Velocities, rad/s or m/s.
    pub velocity: Vec<f64>,
    /// Efforts, N·m or N.
    pub effort: Vec<f64>,
}
ros_type!(JointState, "sensor_msgs", "JointState");
