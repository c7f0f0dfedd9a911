//! What every node shell does around its core: read a sample off a
//! subscription's stream, and hand the core's log records and diagnostics
//! to `log` (stderr and `/rosout`) and `/diagnostics`.

use crate::convert;
use crate::ros::publish;
use ros2_client::{MessageInfo, Publisher};
use wl_msgs::diagnostic_msgs::DiagnosticArray;
use wl_msgs::topics;
use wl_node_core::report::Out;
use wl_node_core::LogLevel;

/// One item of a subscription's stream.
pub enum Input<M> {
    /// A message and who sent it.
    Msg(M, MessageInfo),
    /// A sample that could not be decoded: why.
    Bad(String),
    /// The stream ended (the node is going).
    Closed,
}

/// The stream item `m` as an [`Input`].
pub fn input<M, E: std::fmt::Display>(m: Option<Result<(M, MessageInfo), E>>) -> Input<M> {
    match m {
        Some(Ok((msg, info))) => Input::Msg(msg, info),
        Some(Err(e)) => Input::Bad(e.to_string()),
        None => Input::Closed,
    }
}

/// A core's log record, written through `log`.
pub fn log(level: LogLevel, text: &str) {
    match level {
        LogLevel::Error => log::error!("{text}"),
        LogLevel::Warn => log::warn!("{text}"),
        LogLevel::Info => log::info!("{text}"),
    }
}

/// The node's `/diagnostics` writer and name: where a core's records go.
pub struct Reporter {
    diag: Publisher<DiagnosticArray>,
    node: &'static str,
}

impl Reporter {
    /// Makes the `/diagnostics` writer of the node `node`.
    pub fn new(ros: &mut crate::Ros, node: &'static str) -> anyhow::Result<Self> {
        Ok(Self {
            diag: ros.publisher::<DiagnosticArray>(&topics::DIAGNOSTICS)?,
            node,
        })
    }

    /// Writes a log record or publishes a diagnostic; a message of the
    /// node's own is returned for the shell to encode.
    pub async fn say<M>(&self, o: Out<M>) -> Option<M> {
        match o {
            Out::Publish(m) => return Some(m),
            Out::Log(level, text) => log(level, &text),
            Out::Diagnostic(d) => {
                let msg = convert::diagnostic(self.node, d);
                publish(&self.diag, msg, &topics::DIAGNOSTICS).await;
            }
        }
        None
    }
}
