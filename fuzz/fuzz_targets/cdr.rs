//! Any bytes as the CDR payload of each message type the nodes subscribe
//! to (the first byte picks the type). Decoding may fail; it must not panic,
//! hang or allocate without bound.
#![no_main]
use byteorder::LittleEndian;
use libfuzzer_sys::fuzz_target;
use wl_msgs::{diagnostic_msgs, geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs, std_msgs};

fn decode<T: serde::de::DeserializeOwned>(payload: &[u8]) {
    let _ = cdr_encoding::from_bytes::<T, LittleEndian>(payload);
}

fuzz_target!(|data: &[u8]| {
    let Some((&which, payload)) = data.split_first() else { return };
    match which % 8 {
        0 => decode::<geometry_msgs::Twist>(payload),
        1 => decode::<sensor_msgs::Imu>(payload),
        2 => decode::<sensor_msgs::JointState>(payload),
        3 => decode::<nav_msgs::Odometry>(payload),
        4 => decode::<nav_msgs::Path>(payload),
        5 => decode::<rosgraph_msgs::Clock>(payload),
        6 => decode::<diagnostic_msgs::DiagnosticArray>(payload),
        _ => decode::<std_msgs::Float64MultiArray>(payload),
    }
});
