//! `nav_msgs`: odometry and paths.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{PoseStamped, PoseWithCovariance, TwistWithCovariance};
use crate::ros_type;
use crate::std_msgs::Header;

/// `nav_msgs/msg/Odometry`: a pose in `header.frame_id` and a velocity in
/// `child_frame_id`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Time, and the frame of `pose` (usually `"odom"`).
    pub header: Header,
    /// The frame of `twist` (usually `"base_link"`).
    pub child_frame_id: String,
    /// Pose estimate in `header.frame_id`.
    pub pose: PoseWithCovariance,
    /// Velocity estimate in `child_frame_id`.
    pub twist: TwistWithCovariance,
}
ros_type!(Odometry, "nav_msgs", "Odometry");

/// `nav_msgs/msg/Path`: a sequence of poses, e.g. the driven trajectory.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// Time and frame of the path.
    pub header: Header,
    /// Poses, in order.
    pub poses: Vec<PoseStamped>,
}
ros_type!(Path, "nav_msgs", "Path");
