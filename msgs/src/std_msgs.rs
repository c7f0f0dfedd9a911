//! `std_msgs`: the stamped-message header and generic numeric carriers.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::ros_type;

/// `std_msgs/msg/Header`: when and in which coordinate frame data was taken.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Header {
    /// Acquisition time of the data.
    pub stamp: Time,
    /// tf frame the data is expressed in, e.g. `"base_link"`.
    pub frame_id: String,
}
ros_type!(Header, "std_msgs", "Header");

impl Header {
    /// A header for data taken at `stamp` in frame `frame_id`.
    pub fn new(stamp: Time, frame_id: impl Into<String>) -> Self {
        Self {
            stamp,
            frame_id: frame_id.into(),
        }
    }
}

/// `std_msgs/msg/Float64`: one number, for simple signals (a set point, a
/// measured pressure) that need no header.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64 {
    /// The value.
    pub data: f64,
}
ros_type!(Float64, "std_msgs", "Float64");

/// `std_msgs/msg/MultiArrayDimension`: one axis of a [`MultiArrayLayout`].
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// Name of the axis, e.g. `"joints"`.
    pub label: String,
    /// Number of elements along this axis.
    pub size: u32,
    /// Elements spanned by one step along this axis (and all axes after it).
    pub stride: u32,
}
ros_type!(MultiArrayDimension, "std_msgs", "MultiArrayDimension");

/// `std_msgs/msg/MultiArrayLayout`: how a flat `data` array is shaped.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// Axes, outermost first.
    pub dim: Vec<MultiArrayDimension>,
    /// Elements to skip at the start of `data`.
    pub data_offset: u32,
}
ros_type!(MultiArrayLayout, "std_msgs", "MultiArrayLayout");

/// `std_msgs/msg/Float64MultiArray`: a vector or matrix of numbers, for
/// debug and analysis signals that have no dedicated message.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// Shape of `data`; empty `dim` means a plain vector.
    pub layout: MultiArrayLayout,
    /// The values, flattened.
    pub data: Vec<f64>,
}
ros_type!(Float64MultiArray, "std_msgs", "Float64MultiArray");

impl Float64MultiArray {
    /// A one-dimensional array of `data`, its axis named `label`.
    pub fn vector(label: impl Into<String>, data: Vec<f64>) -> Self {
        let len = u32::try_from(data.len()).unwrap_or(u32::MAX);
        Self {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension {
                    label: label.into(),
                    size: len,
                    stride: len,
                }],
                data_offset: 0,
            },
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_new() {
        let h = Header::new(Time::new(3, 4), "odom");
        assert_eq!(h.stamp, Time::new(3, 4));
        assert_eq!(h.frame_id, "odom");
    }

    #[test]
    fn vector_layout() {
        let a = Float64MultiArray::vector("joints", vec![1.0, 2.0, 3.0]);
        assert_eq!(a.layout.dim.len(), 1);
        assert_eq!(a.layout.dim[0].size, 3);
        assert_eq!(a.layout.dim[0].stride, 3);
        assert_eq!(a.layout.dim[0].label, "joints");
    }
}
