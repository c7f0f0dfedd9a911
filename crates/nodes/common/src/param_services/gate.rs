//! The bound on parameter requests: in size, and in rate (a token bucket).

use super::server::Request;
use wl_msgs::rcl_interfaces as rcl;

/// At most this many names (or parameters) in one request: a node has
/// under 100 parameters, and `ros2 param load` sends them in one set.
pub const MAX_NAMES_PER_REQUEST: usize = 256;

/// At most this many bytes of names and values in one request.
pub const MAX_REQUEST_BYTES: usize = 64 * 1024;

/// Requests a second the services answer, on average ...
pub const REQUESTS_PER_S: f64 = 20.0;

/// ... and in a burst (`ros2 param dump` of every node is a few dozen).
pub const REQUEST_BURST: f64 = 40.0;

/// What the gate of the parameter services lets through: the work one
/// request can cost the node's loop is bounded in size, and the requests
/// in rate (a token bucket), so a flood of them cannot starve control.
#[derive(Debug, Clone)]
pub struct RequestGate {
    tokens: f64,
    last: Option<std::time::Duration>,
    dropped: u64,
}

/// Why a request is not served.
#[derive(Debug, Clone, PartialEq)]
pub enum Gated {
    /// Over the rate: dropped unanswered (answering costs too).
    RateLimited,
    /// Too large: answered with this refusal.
    TooLarge(String),
}

impl Default for RequestGate {
    fn default() -> Self {
        Self {
            tokens: REQUEST_BURST,
            last: None,
            dropped: 0,
        }
    }
}

impl RequestGate {
    /// Whether a request of `names` names and `bytes` bytes, received at
    /// `now` (the node's monotonic time), is served.
    pub fn admit(
        &mut self,
        now: std::time::Duration,
        names: usize,
        bytes: usize,
    ) -> Result<(), Gated> {
        if let Some(l) = self.last {
            let dt = now.saturating_sub(l).as_secs_f64();
            self.tokens = (self.tokens + dt * REQUESTS_PER_S).min(REQUEST_BURST);
        }
        self.last = Some(now);
        if self.tokens < 1.0 {
            self.dropped += 1;
            return Err(Gated::RateLimited);
        }
        self.tokens -= 1.0;
        if names > MAX_NAMES_PER_REQUEST || bytes > MAX_REQUEST_BYTES {
            return Err(Gated::TooLarge(format!(
                "request refused: {names} names, {bytes} bytes; at most {MAX_NAMES_PER_REQUEST} names and {MAX_REQUEST_BYTES} bytes per request"
            )));
        }
        Ok(())
    }

    /// Requests dropped over the rate so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

fn value_bytes(v: &rcl::ParameterValue) -> usize {
    v.string_value.len()
        + v.byte_array_value.len()
        + v.bool_array_value.len()
        + 8 * (v.integer_array_value.len() + v.double_array_value.len())
        + v.string_array_value.iter().map(String::len).sum::<usize>()
        + 8 * v.string_array_value.len()
}

fn names_bytes(names: &[String]) -> (usize, usize) {
    (names.len(), names.iter().map(|n| n.len() + 4).sum())
}

fn params_bytes(ps: &[rcl::Parameter]) -> (usize, usize) {
    (
        ps.len(),
        ps.iter()
            .map(|p| p.name.len() + 4 + 16 + value_bytes(&p.value))
            .sum(),
    )
}

impl Request {
    /// How many names and bytes it carries.
    pub(super) fn size(&self) -> (usize, usize) {
        match self {
            Self::Get(_, q) => names_bytes(&q.names),
            Self::Types(_, q) => names_bytes(&q.names),
            Self::Describe(_, q) => names_bytes(&q.names),
            Self::List(_, q) => names_bytes(&q.prefixes),
            Self::Set(_, q) => params_bytes(&q.parameters),
            Self::Atomic(_, q) => params_bytes(&q.parameters),
        }
    }
}
