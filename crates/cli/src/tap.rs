//! Subscriptions to a topic of any of the node set's message types, handing
//! out each sample as its CDR bytes: what `record` writes into a bag and the
//! Foxglove bridge sends to its clients.
//!
//! ros2-client hands out decoded messages, so each is serialized again with
//! the same CDR codec RustDDS uses; for these plain (final, XCDR1) types that
//! gives the bytes that were on the wire (the 4-byte encapsulation header,
//! little-endian CDR, then the body), as rosbag2 and Foxglove expect them.

use anyhow::{bail, Result};
use futures::stream::{LocalBoxStream, StreamExt};
use ros2_client::{QosProfile, Subscription};
use serde::{de::DeserializeOwned, Serialize};
use std::sync::Arc;
use wl_msgs::topics::Topic;
use wl_msgs::RosType;
use wl_node::Ros;

/// One sample: the index the stream was made with and its CDR bytes (or why
/// it could not be read).
pub type Encoded = (usize, Result<Vec<u8>>);

/// The samples of `s`, encoded; the stream owns the subscription.
fn typed<M: Serialize + DeserializeOwned + 'static>(
    s: Arc<Subscription<M>>,
    index: usize,
) -> LocalBoxStream<'static, Encoded> {
    futures::stream::unfold(s, move |s| async move {
        let bytes = s
            .async_take()
            .await
            .map_err(|e| anyhow::anyhow!("{e}"))
            .and_then(|(m, _)| crate::bag::encode(&m));
        Some(((index, bytes), s))
    })
    .boxed_local()
}

/// A subscription of any of the node set's message types.
/// Samples per topic a recorder may fall behind without losing one: 50 s
/// of a 100 Hz topic; the topic caches then hold up to that many (about
/// 2 MB for /joint_states).
pub const LAG_SAMPLES: i32 = 5_000;

macro_rules! any_subscription {
    ($($variant:ident => $ty:ty),* $(,)?) => {
        /// A subscription of one of the node set's message types.
        pub enum AnySub { $($variant(Arc<Subscription<$ty>>)),* }

        /// A subscription to `t` with the table's reader QoS that loses
        /// nothing while the recorder is up to [`LAG_SAMPLES`] behind.
        pub fn subscribe(ros: &mut Ros, t: &Topic) -> Result<AnySub> {
            $(if t.carries::<$ty>() {
                return Ok(AnySub::$variant(Arc::new(ros.lagging_subscription::<$ty>(t, LAG_SAMPLES)?)));
            })*
            bail!("{}: no message type for {}", t.name, t.ros_type())
        }

        /// A subscription to the topic `name` of type `ros_type`
        /// (`pkg/msg/Type`) with `qos`, or `None` for a type this project
        /// has no layout of.
        pub fn subscribe_any(
            ros: &mut Ros,
            name: &str,
            ros_type: &str,
            qos: QosProfile,
        ) -> Result<Option<AnySub>> {
            $(if ros_type == <$ty>::ros_name() {
                return Ok(Some(AnySub::$variant(Arc::new(ros.subscription_to::<$ty>(name, qos)?))));
            })*
            Ok(None)
        }

        /// Whether this project has the layout of `ros_type` (`pkg/msg/Type`).
        pub fn has_layout(ros_type: &str) -> bool {
            $(ros_type == <$ty>::ros_name() ||)* false
        }

        impl AnySub {
            /// Its samples as CDR bytes, tagged with `index`.
            pub fn stream(&self, index: usize) -> LocalBoxStream<'static, Encoded> {
                match self { $(AnySub::$variant(s) => typed(s.clone(), index)),* }
            }
        }
    };
}

any_subscription! {
    Twist => wl_msgs::geometry_msgs::Twist,
    JointState => wl_msgs::sensor_msgs::JointState,
    Odometry => wl_msgs::nav_msgs::Odometry,
    Imu => wl_msgs::sensor_msgs::Imu,
    Path => wl_msgs::nav_msgs::Path,
    Float64MultiArray => wl_msgs::std_msgs::Float64MultiArray,
    DiagnosticArray => wl_msgs::diagnostic_msgs::DiagnosticArray,
    Log => wl_msgs::rcl_interfaces::Log,
    Clock => wl_msgs::rosgraph_msgs::Clock,
    ParameterEvent => wl_msgs::rcl_interfaces::ParameterEvent,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_topic_of_the_table_has_a_layout_and_others_have_none() {
        for t in wl_msgs::topics::TOPICS {
            assert!(has_layout(&t.ros_type()), "{} {}", t.name, t.ros_type());
        }
        assert!(!has_layout("std_msgs/msg/String"));
        assert!(!has_layout("geometry_msgs/msg/Twist "));
    }
}
