//! ROS 2's discovery settings (Iron and later), read from the environment
//! as rmw implementations read them, and mapped onto RustDDS 0.15.1:
//! `ROS_AUTOMATIC_DISCOVERY_RANGE` (`SUBNET`, `LOCALHOST`, `OFF`,
//! `SYSTEM_DEFAULT`), the older `ROS_LOCALHOST_ONLY=1`, and
//! `ROS_STATIC_PEERS`.
//!
//! RustDDS has no initial-peers list, so static peers are honoured by a
//! [`Relay`] of ours. Every RustDDS participant announces itself (SPDP) to
//! the well-known unicast ports of this host's first twelve participant
//! slots on 127.0.0.1, so that participants of one host find each other
//! without multicast; the relay holds the last of those slots and sends what
//! it hears, unicast, to the same ports of every static peer, which is what
//! an initial-peers list does inside Fast DDS or Cyclone DDS. A peer that
//! hears an announcement answers at once (RustDDS's quick response) to the
//! unicast locators in it, and from then on discovery and data run unicast.
//! One relay serves the whole host: the first process to bind the slot runs
//! it, the others retry each second in case it exits.
//!
//! RustDDS 0.15.1 sends new data and heartbeats only to a reader's multicast
//! locator when it advertises one, so a peer reached over a link without
//! multicast must not advertise one: with static peers and the LOCALHOST
//! range, the participants use only the addresses that reach the peers
//! (not loopback, whose multicast would be advertised); see
//! docs/dev/ros2-client-notes.md.

use std::io;
use std::net::{IpAddr, Ipv4Addr, SocketAddr, SocketAddrV4, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use ros2_client::dds::rustdds::DomainParticipantBuilder;

/// RTPS 9.6.2.3's port constants: PB, DG, PG, d0, d1.
const PORT_BASE: u16 = 7400;
const DOMAIN_GAIN: u16 = 250;
const PARTICIPANT_GAIN: u16 = 2;
const SPDP_MULTICAST_OFFSET: u16 = 0;
const SPDP_UNICAST_OFFSET: u16 = 10;
/// Participant slots announced to on each peer: RustDDS probes the same
/// number on its own host, and ROS 2 hosts seldom hold more participants on
/// one domain.
pub const PEER_PARTICIPANT_SLOTS: u16 = 12;

/// The SPDP multicast port of `domain`.
pub const fn spdp_multicast_port(domain: u16) -> u16 {
    PORT_BASE + DOMAIN_GAIN * domain + SPDP_MULTICAST_OFFSET
}

/// The SPDP unicast port of participant `pid` on `domain`.
pub const fn spdp_unicast_port(domain: u16, pid: u16) -> u16 {
    PORT_BASE + DOMAIN_GAIN * domain + SPDP_UNICAST_OFFSET + PARTICIPANT_GAIN * pid
}

/// How far automatic discovery reaches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Range {
    /// The middleware's default: multicast on every interface (SPDP), and
    /// unicast to the same host's well-known ports.
    #[default]
    Subnet,
    /// This host only: every locator and multicast on loopback.
    Localhost,
    /// No discovery at all, static peers included (as rmw reads OFF).
    Off,
}

/// A discovery setting this process cannot use.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DiscoveryError {
    /// A value of `ROS_AUTOMATIC_DISCOVERY_RANGE` that is none of ROS 2's.
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE = {0:?}: must be SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT"
    )]
    Range(String),
    /// A static peer that does not resolve to an IPv4 address.
    #[error("ROS_STATIC_PEERS: {peer:?} is not an IPv4 address or a host name that resolves to one ({why})")]
    Peer {
        /// The entry as given.
        peer: String,
        /// What the resolver said.
        why: String,
    },
}

/// The discovery settings of this process.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Discovery {
    /// The range.
    pub range: Range,
    /// `ROS_STATIC_PEERS` as given (`;`-separated).
    pub static_peers: Vec<String>,
}

impl Discovery {
    /// From the environment of this process.
    pub fn from_env() -> Result<Self, DiscoveryError> {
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
    ) -> Result<Self, DiscoveryError> {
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
            Some(other) => return Err(DiscoveryError::Range(other.to_owned())),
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

    /// The static peers' addresses; none when the range is OFF.
    pub fn peers(&self) -> Result<Vec<Ipv4Addr>, DiscoveryError> {
        if self.range == Range::Off {
            return Ok(Vec::new());
        }
        let mut out = Vec::new();
        for p in &self.static_peers {
            let bad = |why: String| DiscoveryError::Peer {
                peer: p.clone(),
                why,
            };
            let addr = (p.as_str(), 0)
                .to_socket_addrs()
                .map_err(|e| bad(e.to_string()))?
                .find_map(|a| match a.ip() {
                    IpAddr::V4(v4) => Some(v4),
                    IpAddr::V6(_) => None,
                })
                .ok_or_else(|| bad("no IPv4 address".into()))?;
            if !out.contains(&addr) {
                out.push(addr);
            }
        }
        Ok(out)
    }

    /// `dpb` restricted to the range. LOCALHOST with static peers means this
    /// host's addresses towards the peers only (not loopback: see the
    /// module's comment); this host's own participants then meet through
    /// RustDDS's same-host announcements and talk over those addresses.
    pub fn apply(
        &self,
        dpb: DomainParticipantBuilder,
        peers: &[Ipv4Addr],
    ) -> DomainParticipantBuilder {
        match self.range {
            Range::Subnet => dpb,
            Range::Localhost if peers.is_empty() => dpb
                .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
                .same_host_loopback(true),
            Range::Localhost => {
                let mut nets = Vec::new();
                for own in peers.iter().filter_map(|p| address_towards(*p)) {
                    if !nets.contains(&IpAddr::V4(own)) {
                        nets.push(IpAddr::V4(own));
                    }
                }
                dpb.with_only_networks(nets).same_host_loopback(true)
            }
            Range::Off => dpb
                .with_only_networks(std::iter::empty::<IpAddr>())
                .same_host_loopback(false),
        }
    }

    /// What to tell the user once, at start, when static peers are given
    /// but cannot take effect.
    pub fn warning(&self) -> Option<String> {
        (self.range == Range::Off && !self.static_peers.is_empty()).then(|| {
            format!(
                "ROS_STATIC_PEERS ({}) is ignored: ROS_AUTOMATIC_DISCOVERY_RANGE=OFF turns all \
                 discovery off, as in rmw",
                self.static_peers.join(";")
            )
        })
    }
}

/// This host's address on the route to `peer` (no packet is sent: a UDP
/// `connect` only picks the route).
fn address_towards(peer: Ipv4Addr) -> Option<Ipv4Addr> {
    let s = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).ok()?;
    s.connect((peer, spdp_multicast_port(0))).ok()?;
    match s.local_addr().ok()? {
        SocketAddr::V4(a) => Some(*a.ip()),
        SocketAddr::V6(_) => None,
    }
}

/// The sender's GUID prefix of an RTPS datagram ("RTPS", version, vendor,
/// then the 12-byte prefix).
fn rtps_sender(datagram: &[u8]) -> Option<[u8; 12]> {
    if datagram.len() < 20 || &datagram[..4] != b"RTPS" {
        return None;
    }
    datagram[8..20].try_into().ok()
}

/// The participant slot the relay listens on: the last one RustDDS
/// announces to on its own host, taken by a participant only when eleven
/// others already run on the domain.
pub const RELAY_SLOT: u16 = 11;

/// Forwards this host's SPDP announcements to static peers; see the
/// module's comment. Stops when dropped.
pub struct Relay {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Relay {
    /// Starts relaying `domain`'s announcements to `peers`, now or, while
    /// another process of this host relays, as soon as it stops.
    pub fn start(domain: u16, peers: Vec<Ipv4Addr>) -> io::Result<Self> {
        let send = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0))?;
        let targets: Vec<SocketAddrV4> = peers
            .iter()
            .flat_map(|p| {
                (0..PEER_PARTICIPANT_SLOTS)
                    .map(move |pid| SocketAddrV4::new(*p, spdp_unicast_port(domain, pid)))
            })
            .collect();
        let slot = SocketAddrV4::new(Ipv4Addr::LOCALHOST, spdp_unicast_port(domain, RELAY_SLOT));
        let stop = Arc::new(AtomicBool::new(false));
        let thread = std::thread::Builder::new()
            .name("wl static peers".into())
            .spawn({
                let stop = stop.clone();
                move || relay_loop(slot, &send, &targets, &stop)
            })?;
        Ok(Self {
            stop,
            thread: Some(thread),
        })
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn relay_loop(slot: SocketAddrV4, send: &UdpSocket, targets: &[SocketAddrV4], stop: &AtomicBool) {
    let tick = Duration::from_millis(100);
    let mut buf = vec![0u8; 65_536];
    let mut listen: Option<UdpSocket> = None;
    let mut last_try: Option<std::time::Instant> = None;
    while !stop.load(Ordering::Relaxed) {
        let Some(sock) = &listen else {
            // Another process of this host relays; take over when it stops.
            if last_try.is_none_or(|t| t.elapsed() >= Duration::from_secs(1)) {
                last_try = Some(std::time::Instant::now());
                match UdpSocket::bind(slot).and_then(|s| s.set_read_timeout(Some(tick)).map(|()| s))
                {
                    Ok(s) => {
                        log::debug!("relaying this host's DDS announcements to ROS_STATIC_PEERS");
                        listen = Some(s);
                    }
                    Err(e) if e.kind() == io::ErrorKind::AddrInUse => {}
                    Err(e) => {
                        log::error!("ROS_STATIC_PEERS: cannot listen on {slot}: {e}");
                        return;
                    }
                }
            }
            std::thread::sleep(tick);
            continue;
        };
        let n = match sock.recv_from(&mut buf) {
            Ok((n, _)) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock
                        | io::ErrorKind::TimedOut
                        | io::ErrorKind::Interrupted
                ) =>
            {
                continue
            }
            Err(e) => {
                log::error!("ROS_STATIC_PEERS: cannot read announcements: {e}");
                return;
            }
        };
        if rtps_sender(&buf[..n]).is_some() {
            for t in targets {
                // A peer slot without a participant refuses with ICMP; that
                // is expected and not worth a line.
                let _ = send.send_to(&buf[..n], t);
            }
        }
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
    fn static_peers_resolve_and_are_dropped_only_when_discovery_is_off() {
        let d = Discovery::parse(None, None, Some("10.0.0.2; 10.0.0.3;10.0.0.2;")).unwrap();
        assert_eq!(d.static_peers, ["10.0.0.2", "10.0.0.3", "10.0.0.2"]);
        assert_eq!(
            d.peers().unwrap(),
            [Ipv4Addr::new(10, 0, 0, 2), Ipv4Addr::new(10, 0, 0, 3)]
        );
        assert_eq!(d.warning(), None);
        let off = Discovery::parse(Some("OFF"), None, Some("10.0.0.2")).unwrap();
        assert!(off.peers().unwrap().is_empty());
        assert!(off.warning().unwrap().contains("10.0.0.2"));
        let bad = Discovery::parse(None, None, Some("no such host.invalid")).unwrap();
        let e = bad.peers().unwrap_err().to_string();
        assert!(e.contains("no such host.invalid"), "{e}");
    }

    #[test]
    fn ports_are_rtps_well_known_ones() {
        // RTPS 9.6.2.3 with the default constants: domain 0, participant 0.
        assert_eq!(spdp_multicast_port(0), 7400);
        assert_eq!(spdp_unicast_port(0, 0), 7410);
        assert_eq!(spdp_unicast_port(2, 3), 7400 + 500 + 10 + 6);
    }

    #[test]
    fn only_rtps_datagrams_name_a_sender() {
        let mut d = b"RTPS\x02\x04\x01\x12".to_vec();
        d.extend(1..=12u8);
        assert_eq!(rtps_sender(&d), Some(core::array::from_fn(|i| i as u8 + 1)));
        assert_eq!(rtps_sender(&d[..19]), None);
        d[0] = b'X';
        assert_eq!(rtps_sender(&d), None);
    }
}
