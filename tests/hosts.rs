//! The node set split across two hosts. Two network namespaces inside the
//! suite's private one stand for two computers: each holds its loopback and
//! one end of a veth pair (10.0.0.1/24 and 10.0.0.2/24, addresses of this
//! test's own that exist only inside them), with multicast routed on the
//! veth, so every DDS packet between the hosts crosses that link. Host A
//! runs plant_sim and terrain_pitch under `launch --only` (which drives and
//! records the scenario), host B the optimiser and the controller, started
//! by hand with the same scenario and parameters.
//!
//! The second test turns multicast off on the link, as on a VPN tunnel, and
//! gives each host `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` with
//! `ROS_STATIC_PEERS` naming the other, ROS 2's recipe for such links:
//! discovery and data between the hosts are then unicast only.

// Helpers below panic on failure, as the tests they serve.
#![allow(clippy::unwrap_used)]

use crate::util::lockstep::{
    assert_bit_for_bit, batch_trace, differences, fresh_domain, wheel_loader_bin, Table,
};
use crate::util::root;
use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use wl_msgs::topics::nodes;

/// A host: a process holding a network namespace of its own, into which
/// programs are started with `nsenter`.
struct Host {
    holder: Child,
}

impl Host {
    fn new() -> Self {
        let holder = Command::new("unshare")
            .args(["-n", "sleep", "3600"])
            .stdin(Stdio::null())
            .spawn()
            .expect("unshare (util-linux) starts");
        let pid = holder.id();
        // Wait until the holder is in its own namespace, not ours.
        let ours = std::fs::read_link("/proc/self/ns/net").unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        while std::fs::read_link(format!("/proc/{pid}/ns/net"))
            .ok()
            .as_ref()
            == Some(&ours)
        {
            assert!(Instant::now() < deadline, "unshare -n did not take effect");
            std::thread::sleep(Duration::from_millis(10));
        }
        Self { holder }
    }

    fn pid(&self) -> String {
        self.holder.id().to_string()
    }

    /// `program args…` inside this host.
    fn command(&self, program: &std::path::Path) -> Command {
        let mut c = Command::new("nsenter");
        c.args(["-t", &self.pid(), "-n", "--"]).arg(program);
        c
    }

    /// Runs `ip args…` inside this host; panics when it fails.
    fn ip(&self, args: &str) {
        let st = self
            .command(std::path::Path::new("ip"))
            .args(args.split_whitespace())
            .status()
            .expect("ip (iproute2) runs");
        assert!(st.success(), "ip {args} failed in host {}", self.pid());
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        let _ = self.holder.kill();
        let _ = self.holder.wait();
    }
}

/// Two hosts joined by a veth pair, multicast routed on it, or with
/// `multicast` false, off on it and routed on each loopback only.
fn two_hosts(multicast: bool) -> (Host, Host) {
    crate::util::require_private_network();
    let (a, b) = (Host::new(), Host::new());
    let st = Command::new("ip")
        .args(["link", "add", "wla", "netns", &a.pid(), "type", "veth"])
        .args(["peer", "name", "wlb", "netns", &b.pid()])
        .status()
        .expect("ip (iproute2) runs");
    assert!(st.success(), "cannot make a veth pair");
    for (h, dev, addr) in [(&a, "wla", "10.0.0.1/24"), (&b, "wlb", "10.0.0.2/24")] {
        h.ip("link set lo up multicast on");
        h.ip(&format!("addr add {addr} dev {dev}"));
        if multicast {
            h.ip(&format!("link set {dev} up multicast on"));
            h.ip(&format!("route add 224.0.0.0/4 dev {dev}"));
        } else {
            h.ip(&format!("link set {dev} up multicast off"));
            h.ip("route add 224.0.0.0/4 dev lo");
        }
    }
    (a, b)
}

/// Kills the children on drop (by PID), however the test ends.
struct Procs(Vec<Child>);

impl Drop for Procs {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Lockstep across the two hosts reproduces the batch simulator as it does
/// on one host (every column bit for bit), so the machine follows its
/// setpoint exactly as on one computer. Prints the
/// run's wall time per control period, each of which crosses the link
/// twice (state to host B, commands back).
#[test]
fn hosts_the_node_set_split_across_two_hosts_in_lockstep_is_the_batch_simulator() {
    split_across_hosts(true);
}

/// The same with multicast off between the hosts and each naming the other
/// in `ROS_STATIC_PEERS` (unicast discovery).
#[test]
fn hosts_split_across_two_hosts_without_multicast_finds_its_half_through_static_peers() {
    split_across_hosts(false);
}

/// The discovery variables of a host that reaches `peer` without multicast.
fn unicast_discovery(multicast: bool, peer: &str) -> Vec<(&'static str, String)> {
    if multicast {
        Vec::new()
    } else {
        vec![
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST".into()),
            ("ROS_STATIC_PEERS", peer.into()),
        ]
    }
}

fn split_across_hosts(multicast: bool) {
    let (a, b) = two_hosts(multicast);
    let name = "ramp_10deg";
    let scn = root().join(format!("config/scenarios/{name}.yaml"));
    let params = root().join("config/iha_machine.yaml");
    let domain = fresh_domain().to_string();
    let node = |n: &str| wheel_loader_bin().with_file_name(n);
    let mut remote = Procs(Vec::new());
    for n in [nodes::POWER_OPTIMIZER, nodes::CRUISE_CONTROLLER] {
        let child = b
            .command(&node(n))
            .current_dir(root())
            .arg("--scenario")
            .arg(&scn)
            .args(["--ros-args", "--params-file"])
            .arg(&params)
            .args(["-p", "lockstep:=true"])
            .env("ROS_DOMAIN_ID", &domain)
            .envs(unicast_discovery(multicast, "10.0.0.1"))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("node starts on host B");
        remote.0.push(child);
    }
    let out = std::env::temp_dir().join(format!("wl-hosts-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let started = Instant::now();
    let mut launch = a
        .command(&wheel_loader_bin())
        .current_dir(root())
        .args(["launch", "--lockstep", "--stall-timeout", "60"])
        .args(["--only", "plant_sim,terrain_pitch", "--scenario"])
        .arg(&scn)
        .arg("--out")
        .arg(&out)
        .env("ROS_DOMAIN_ID", &domain)
        .envs(unicast_discovery(multicast, "10.0.0.2"))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("launch starts on host A");
    let mut err = String::new();
    launch
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let st = launch.wait().unwrap();
    let wall_s = started.elapsed().as_secs_f64();
    assert!(st.success(), "launch on host A failed:\n{err}");
    assert!(
        err.contains("expecting power_optimizer, cruise_controller on the graph"),
        "{err}"
    );
    let ls = Table::parse(&std::fs::read_to_string(out.join("trace.csv")).unwrap());
    let batch = batch_trace(name);
    let diff = differences(&ls, &batch);
    assert_bit_for_bit(&format!("{name} across hosts"), &diff);
    let periods = ls.rows.len() as f64;
    eprintln!(
        "{err}\n{name} across two hosts (multicast {multicast}): lockstep run {wall_s:.1} s, {:.2} ms per control period \
         (two crossings each, with start-up); differs from the batch in {diff:?}",
        1e3 * wall_s / periods
    );
    drop(remote);
    let _ = std::fs::remove_dir_all(&out);
}
