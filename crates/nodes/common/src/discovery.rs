//! ROS 2's discovery settings (Iron and later), read from the environment
//! as rmw implementations read them, and mapped onto what RustDDS 0.15.1
//! can do: `ROS_AUTOMATIC_DISCOVERY_RANGE` (`SUBNET`, `LOCALHOST`, `OFF`,
//! `SYSTEM_DEFAULT`), the older `ROS_LOCALHOST_ONLY=1`, and
//! `ROS_STATIC_PEERS`, which RustDDS has no API for (no initial-peers list).

use std::net::{IpAddr, Ipv4Addr};

use ros2_client::dds::rustdds::DomainParticipantBuilder;

/// How far automatic discovery reaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Range {
    /// The middleware's default: multicast on every interface (SPDP), and
    /// unicast to the same host's well-known ports.
    #[default]
    Subnet,
    /// This host only: every locator and multicast on loopback.
    Localhost,
    /// No automatic discovery: no interface, no same-host announcements.
    Off,
}

/// A value of `ROS_AUTOMATIC_DISCOVERY_RANGE` that is none of ROS 2's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "ROS_AUTOMATIC_DISCOVERY_RANGE = {0:?}: must be SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT"
)]
pub struct RangeError(pub String);

/// The discovery settings of this process.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Discovery {
    /// The range.
    pub range: Range,
    /// `ROS_STATIC_PEERS` as given (`;`-separated), which cannot be honoured.
    pub static_peers: Vec<String>,
}

impl Discovery {
    /// From the environment of this process.
    pub fn from_env() -> Result<Self, RangeError> {
        let var = |k: &str| std::env::var(k).ok();
        Self::parse(
            var("ROS_AUTOMATIC_DISCOVERY_RANGE").as_deref(),
            var("ROS_LOCALHOST_ONLY").as_deref(),
            var("ROS_STATIC_PEERS").as_deref(),
        )
    }

    /// From the variables' values (`None`: unset). An unset or empty range
    /// is the default, as in rmw; `ROS_LOCALHOST_ONLY=1` means LOCALHOST
    /// when no range is set.
    pub fn parse(
        range: Option<&str>,
        localhost_only: Option<&str>,
        static_peers: Option<&str>,
    ) -> Result<Self, RangeError> {
        let range = match range.map(str::trim) {
            None | Some("") => {
                if localhost_only.map(str::trim) == Some("1") {
                    Range::Localhost
                } else {
                    Range::Subnet
                }
            }
            Some("SUBNET") | Some("SYSTEM_DEFAULT") => Range::Subnet,
            Some("LOCALHOST") => Range::Localhost,
            Some("OFF") => Range::Off,
            Some(other) => return Err(RangeError(other.to_owned())),
        };
        let static_peers = static_peers
            .unwrap_or("")
            .split(';')
            .map(str::trim)
            .filter(|p| !p.is_empty())
            .map(str::to_owned)
            .collect();
        Ok(Self {
            range,
            static_peers,
        })
    }

    /// `dpb` restricted to the range.
    pub fn apply(&self, dpb: DomainParticipantBuilder) -> DomainParticipantBuilder {
        match self.range {
            Range::Subnet => dpb,
            Range::Localhost => dpb
                .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
                .same_host_loopback(true),
            Range::Off => dpb
                .with_only_networks(std::iter::empty::<IpAddr>())
                .same_host_loopback(false),
        }
    }

    /// What to tell the user once, at start: static peers are ignored.
    pub fn warning(&self) -> Option<String> {
        (!self.static_peers.is_empty()).then(|| {
            format!(
                "ROS_STATIC_PEERS ({}) is ignored: RustDDS 0.15.1 has no initial-peers list; \
                 discovery is multicast{}",
                self.static_peers.join(";"),
                match self.range {
                    Range::Subnet => "",
                    Range::Localhost => " on this host",
                    Range::Off => " (and off: ROS_AUTOMATIC_DISCOVERY_RANGE=OFF)",
                }
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_variables_read_as_rmw_reads_them() {
        let p = |r, l, s| Discovery::parse(r, l, s).map(|d| d.range);
        assert_eq!(p(None, None, None), Ok(Range::Subnet));
        assert_eq!(p(Some(""), None, None), Ok(Range::Subnet));
        assert_eq!(p(Some("SYSTEM_DEFAULT"), None, None), Ok(Range::Subnet));
        assert_eq!(p(Some("LOCALHOST"), None, None), Ok(Range::Localhost));
        assert_eq!(p(Some("OFF"), None, None), Ok(Range::Off));
        assert_eq!(p(None, Some("1"), None), Ok(Range::Localhost));
        assert_eq!(p(Some("SUBNET"), Some("1"), None), Ok(Range::Subnet));
        let e = p(Some("localhost"), None, None).unwrap_err();
        assert!(e.to_string().contains("LOCALHOST, OFF"), "{e}");
    }

    #[test]
    fn static_peers_are_listed_and_warned_about() {
        let d = Discovery::parse(None, None, Some("10.0.0.2; 10.0.0.3;")).unwrap();
        assert_eq!(d.static_peers, ["10.0.0.2", "10.0.0.3"]);
        assert!(d.warning().unwrap().contains("10.0.0.2;10.0.0.3"));
        assert_eq!(Discovery::parse(None, None, Some("")).unwrap().warning(), None);
    }
}
