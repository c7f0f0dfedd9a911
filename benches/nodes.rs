//! Benchmark of the node set (not a timed test): the four release nodes as
//! processes at 100 Hz for at least 10,000 control cycles, the machine
//! cruising at 9 km/h on level ground.
//!
//! - latency from the plant publishing a state sample to the plant receiving
//!   the stroke command that answers it (plant → optimiser → controller →
//!   plant), measured inside `plant_sim` (`--latency-out`): p50, p99, max;
//! - where that time goes, hop by hop, for the first machine: the bench's
//!   own reader of `/joint_states`, `/power_optimizer/command` and
//!   `/cruise_controller/command` joins each state with the commands that
//!   answer it (the commands carry the state's stamp) by the writers' DDS
//!   source timestamps (set when a node publishes, on the clock all
//!   processes here share): state → optimiser's command (its delivery and
//!   the optimiser's work), → controller's command (the optimiser command's
//!   delivery and the controller's work); the rest of the plant's latency is
//!   the controller command's delivery. The (best-effort) reader costs each writer one
//!   more copy per sample;
//! - CPU share (of one core) and resident memory of each node, from
//!   `/proc/<pid>/stat` and `/proc/<pid>/status` over the measured span;
//! - when Cyclone DDS's `ddsperf` is installed (Debian `cyclonedds-tools`),
//!   its own round trip (ping/pong at 100 Hz, two hops, C) right after the
//!   measured span, in the same network namespace, so the ratio is read in
//!   one run.
//!
//! Targets (issue 19): p50 < 0.5 ms and p99 < 1 ms for the three hops;
//! each node < 2.5 % of a core and < 30 MB RSS.
//!
//! Run it inside a private network namespace:
//! `scripts/in-netns cargo bench --bench nodes [-- --cycles N] [--realtime PRIO] [--machines N] [--composed]`
//! (`WL_BENCH_BIN_DIR=DIR`: the node binaries of DIR, e.g. a copy of an
//! earlier build's, to compare two builds alternately at the same load).
//!
//! `--machines N` runs N machines on the domain, each a node set in its own
//! namespace (`/loader1` … `/loaderN`, as `launch --namespace`; one machine
//! runs in the root namespace), and reports each machine's CPU, RSS and
//! latency beside the per-node table.
//!
//! `--composed` runs each machine as one `node_container` process (the four
//! node cores in one process, `launch --composed`): the state reaches the
//! controllers and their command the plant in memory, and every topic is
//! still published on DDS.
//!
//! `--realtime PRIO` starts every node under `chrt -f PRIO` (SCHED_FIFO, as
//! ROS 2's real-time guidance does for control loops; needs root or
//! CAP_SYS_NICE): on a machine shared with other work the tail latency is
//! then the node set's own, not the scheduler's.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use wl_msgs::geometry_msgs::{Twist, Vector3};
use wl_msgs::sensor_msgs::JointState;
use wl_msgs::topics::{self, nodes};

/// /proc reports CPU time in USER_HZ ticks, 100 a second on Linux.
const USER_HZ: f64 = 100.0;

fn cpu_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // Fields after the parenthesised command name; utime and stime are 14 and 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    Some(f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?)
}

fn status_kib(pid: u32, key: &str) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    s.lines()
        .find(|l| l.starts_with(key))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

fn quantile(sorted: &[u64], q: f64) -> u64 {
    let n = sorted.len();
    sorted[((q * n as f64).ceil() as usize).clamp(1, n) - 1]
}

fn main() -> anyhow::Result<()> {
    wl_node::require_private_network()?;
    let mut cycles: u64 = 10_000;
    let mut realtime: Option<u8> = None;
    let mut machines: usize = 1;
    let mut composed = false;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        if a == "--composed" {
            composed = true;
        } else if a == "--machines" {
            machines = it
                .next()
                .and_then(|v| v.parse().ok())
                .filter(|n| (1..=16).contains(n))
                .ok_or_else(|| anyhow::anyhow!("--machines needs a number 1-16"))?;
        } else if a == "--cycles" {
            cycles = it
                .next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| anyhow::anyhow!("--cycles needs a number"))?;
        } else if a == "--realtime" {
            realtime = Some(
                it.next()
                    .and_then(|v| v.parse().ok())
                    .filter(|p| (1..=99).contains(p))
                    .ok_or_else(|| anyhow::anyhow!("--realtime needs a priority 1-99"))?,
            );
        }
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    // `WL_BENCH_BIN_DIR`: the nodes of another build (a before/after
    // comparison run alternately at the same load).
    let bin_dir = match std::env::var_os("WL_BENCH_BIN_DIR") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_BIN_EXE_wheel-loader"))
            .parent()
            .ok_or_else(|| anyhow::anyhow!("no binary directory"))?
            .to_path_buf(),
    };
    let domain: u16 = 97;
    let namespaces: Vec<String> = if machines == 1 {
        vec!["/".into()]
    } else {
        (1..=machines).map(|k| format!("/loader{k}")).collect()
    };
    let lat_file = |m: usize| {
        std::env::temp_dir().join(format!("wl-bench-latency-{}-{m}.txt", std::process::id()))
    };
    // (machine, node, process)
    let mut procs: Vec<(usize, &str, Child)> = Vec::new();
    let per_machine: &[&str] = if composed {
        &["node_container"]
    } else {
        &nodes::ALL
    };
    for (m, ns) in namespaces.iter().enumerate() {
        for &n in per_machine {
            let mut c = match realtime {
                Some(prio) => {
                    let mut c = Command::new("chrt");
                    c.arg("-f").arg(prio.to_string()).arg(bin_dir.join(n));
                    c
                }
                None => Command::new(bin_dir.join(n)),
            };
            c.current_dir(&root)
                .env("ROS_DOMAIN_ID", domain.to_string())
                .env("ROS_DISTRO", "jazzy")
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::null());
            if n == nodes::PLANT_SIM || n == "node_container" {
                c.arg("--latency-out").arg(lat_file(m));
            }
            c.args(["--ros-args", "-r", &format!("__ns:={ns}")]);
            procs.push((m, n, c.spawn()?));
        }
    }

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let result = rt.block_on(async {
        // One operator per machine, in its namespace; the first also reads
        // the hops.
        let mut ops = Vec::new();
        let mut hops: Option<HopReaders> = None;
        for ns in &namespaces {
            // On the nodes' domain (the bench's own environment may name none).
            let mut ros = wl_node::Ros::open("bench", ns, domain, &Default::default())?;
            let vel = ros.publisher::<Twist>(&topics::CMD_VEL)?;
            if hops.is_none() {
                hops = Some(HopReaders::new(&mut ros)?);
            }
            ros.spin()?;
            // Three subscribers in their own processes, one container's.
            let want = if composed { 1 } else { 3 };
            let matched = ros
                .wait_until(Duration::from_secs(60), |n| {
                    n.subscription_count(&vel) >= want
                })
                .await?;
            if !matched {
                anyhow::bail!("the nodes of {ns} did not subscribe to /cmd_vel within 60 s");
            }
            ops.push((ros, vel));
        }
        let twist = Twist {
            linear: Vector3::new(2.5, 0.0, 0.0),
            angular: Vector3::default(),
        };
        // Warm up: matched, accelerated and cruising.
        let warm = Instant::now();
        while warm.elapsed() < Duration::from_secs(15) {
            // At 10 Hz: well inside the 0.5 s deadman (docs/safety.md).
            for (_, vel) in &ops {
                wl_node::publish(vel, twist, &topics::CMD_VEL).await;
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        let t0 = Instant::now();
        let c0: Vec<Option<u64>> = procs.iter().map(|(_, _, c)| cpu_ticks(c.id())).collect();
        let span = Duration::from_secs_f64(cycles as f64 * 0.01);
        eprintln!(
            "bench: measuring {cycles} cycles ({:.0} s)",
            span.as_secs_f64()
        );
        let mut seen = HopTimes::default();
        let hops = hops.ok_or_else(|| anyhow::anyhow!("no machine"))?;
        // The readers keep the last 10 samples (100 ms): drained every 5 ms.
        let mut last_vel = Instant::now();
        let mut first = true;
        while t0.elapsed() < span {
            if first || last_vel.elapsed() >= Duration::from_millis(100) {
                for (_, vel) in &ops {
                    wl_node::publish(vel, twist, &topics::CMD_VEL).await;
                }
                last_vel = Instant::now();
                first = false;
            }
            hops.drain(&mut seen);
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        let wall = t0.elapsed().as_secs_f64();
        let usage: Vec<(f64, u64, u64)> = procs
            .iter()
            .zip(&c0)
            .map(|((_, _, c), start)| {
                let cpu = match (start, cpu_ticks(c.id())) {
                    (Some(a), Some(b)) => (b - a) as f64 / USER_HZ / wall,
                    _ => f64::NAN,
                };
                (
                    cpu,
                    status_kib(c.id(), "VmRSS:").unwrap_or(0),
                    status_kib(c.id(), "VmHWM:").unwrap_or(0),
                )
            })
            .collect();
        drop(hops);
        for (ros, vel) in ops {
            drop(vel);
            ros.shutdown().await;
        }
        anyhow::Ok((usage, seen))
    });

    // Stop the nodes (the plant writes its latencies on the way out).
    for (_, _, c) in &procs {
        if let Ok(pid) = i32::try_from(c.id()) {
            let _ = nix::sys::signal::kill(
                nix::unistd::Pid::from_raw(pid),
                nix::sys::signal::Signal::SIGINT,
            );
        }
    }
    for (_, _, c) in &mut procs {
        let _ = c.wait();
    }
    let (usage, seen) = result?;
    // Each machine's plant measured from its start; keep the last `cycles`.
    let mut all: Vec<u64> = Vec::new();
    let mut per_machine = Vec::new();
    for m in 0..namespaces.len() {
        let text = std::fs::read_to_string(lat_file(m))?;
        let _ = std::fs::remove_file(lat_file(m));
        let mut lat: Vec<u64> = text.lines().filter_map(|l| l.parse().ok()).collect();
        let skip = lat.len().saturating_sub(cycles as usize);
        let mut lat = lat.split_off(skip);
        lat.sort_unstable();
        if lat.is_empty() {
            anyhow::bail!("the plant of {} measured no latency", namespaces[m]);
        }
        per_machine.push((quantile(&lat, 0.5), quantile(&lat, 0.99)));
        all.extend(lat);
    }
    all.sort_unstable();
    let lat = all;
    let (p50, p99, max) = (
        quantile(&lat, 0.5),
        quantile(&lat, 0.99),
        quantile(&lat, 1.0),
    );
    println!(
        "latency state -> stroke command over {} cycles of {} machine(s){}{}: p50 {p50} us, p99 {p99} us, max {max} us (targets p50 < 500 us: {}, p99 < 1000 us: {})",
        lat.len(),
        namespaces.len(),
        if composed { ", composed" } else { "" },
        realtime.map_or(String::new(), |p| format!(" (SCHED_FIFO {p})")),
        if p50 < 500 { "met" } else { "missed" },
        if p99 < 1000 { "met" } else { "missed" }
    );
    seen.report(p50);
    ddsperf_round_trip();
    if namespaces.len() > 1 {
        println!("| machine | CPU (% of a core, 4 nodes) | RSS (MiB, 4 nodes) | latency p50 (us) | p99 (us) |");
        // (Composed: the one process holds the four nodes.)
        println!("| --- | --- | --- | --- | --- |");
        for (m, ns) in namespaces.iter().enumerate() {
            let (cpu, rss) = procs
                .iter()
                .zip(&usage)
                .filter(|((pm, _, _), _)| *pm == m)
                .fold((0.0, 0u64), |(c, r), (_, u)| (c + u.0, r + u.1));
            println!(
                "| {ns} | {:.2} | {:.1} | {} | {} |",
                100.0 * cpu,
                rss as f64 / 1024.0,
                per_machine[m].0,
                per_machine[m].1
            );
        }
    }
    println!("| node | CPU (% of a core) | RSS (MiB) | peak RSS (MiB) |");
    println!("| --- | --- | --- | --- |");
    for ((m, n, _), (cpu, rss, hwm)) in procs.iter().zip(&usage) {
        let n = if namespaces.len() > 1 {
            format!("{}/{n}", namespaces[*m])
        } else {
            (*n).to_owned()
        };
        println!(
            "| {n} | {:.2} | {:.1} | {:.1} |",
            100.0 * cpu,
            *rss as f64 / 1024.0,
            *hwm as f64 / 1024.0
        );
    }
    // Issue 19's bound for each node at 100 Hz; a composed process holds
    // all four nodes, so its share of each bound is four nodes'.
    let nodes_per_process = if composed { nodes::ALL.len() } else { 1 };
    let n = nodes_per_process as f64;
    let cpu_ok = usage.iter().all(|u| u.0 < 0.025 * n);
    let rss_ok = usage
        .iter()
        .all(|u| (u.2 as f64) < n * 30.0 * 1000.0 * 1000.0 / 1024.0);
    println!(
        "targets: CPU < 2.5 % each node{}: {}; RSS < 30 MB each node: {}",
        if composed {
            format!(
                " ({nodes_per_process} nodes a process: < {:.0} %, < {:.0} MB)",
                2.5 * n,
                30.0 * n
            )
        } else {
            String::new()
        },
        if cpu_ok { "met" } else { "missed" },
        if rss_ok { "met" } else { "missed" }
    );
    Ok(())
}

/// The first machine's state and command readers (hop timing).
struct HopReaders {
    states: ros2_client::Subscription<JointState>,
    optimizer: ros2_client::Subscription<JointState>,
    controller: ros2_client::Subscription<JointState>,
}

/// Source timestamps (ns) by the state's stamp (ns) they belong to.
#[derive(Default)]
struct HopTimes {
    states: HashMap<i64, i64>,
    optimizer: HashMap<i64, i64>,
    controller: HashMap<i64, i64>,
}

impl HopReaders {
    fn new(ros: &mut wl_node::Ros) -> anyhow::Result<Self> {
        // Best-effort, as the nodes read them: a reliable reader's ACKNACK
        // per sample would wake each writer once more in the path measured.
        Ok(Self {
            states: ros.loop_subscription(&topics::JOINT_STATES)?,
            optimizer: ros.loop_subscription(&topics::OPTIMIZER_COMMAND)?,
            controller: ros.loop_subscription(&topics::CRUISE_COMMAND)?,
        })
    }

    /// Takes what the three readers hold and notes its times.
    fn drain(&self, into: &mut HopTimes) {
        for (sub, to) in [
            (&self.states, &mut into.states),
            (&self.optimizer, &mut into.optimizer),
            (&self.controller, &mut into.controller),
        ] {
            while let Ok(Some((js, info))) = sub.take() {
                if let Some(src) = info.source_timestamp() {
                    to.insert(wl_node::convert::stamp_of(&js.header).0, src.to_nanos());
                }
            }
        }
    }
}

impl HopTimes {
    /// Prints the hop quantiles; `total_p50_us` is the plant's state →
    /// command latency, of which the rest is the last delivery.
    fn report(&self, total_p50_us: u64) {
        let mut to_optimizer = Vec::new();
        let mut to_controller = Vec::new();
        for (stamp, js) in &self.states {
            let (Some(o), Some(c)) = (self.optimizer.get(stamp), self.controller.get(stamp)) else {
                continue;
            };
            to_optimizer.push(u64::try_from((o - js) / 1000).unwrap_or(0));
            to_controller.push(u64::try_from((c - o.max(js)) / 1000).unwrap_or(0));
        }
        if to_optimizer.is_empty() {
            println!(
                "hops: no state was seen with both its commands ({} states, {} optimiser and {} controller commands read)",
                self.states.len(),
                self.optimizer.len(),
                self.controller.len()
            );
            return;
        }
        to_optimizer.sort_unstable();
        to_controller.sort_unstable();
        let (o50, c50) = (quantile(&to_optimizer, 0.5), quantile(&to_controller, 0.5));
        println!(
            "hops over {} states (first machine, DDS source timestamps): state -> optimiser command p50 {o50} us, p99 {} us; -> controller command p50 {c50} us, p99 {} us; controller command -> plant (the rest of the p50) {} us",
            to_optimizer.len(),
            quantile(&to_optimizer, 0.99),
            quantile(&to_controller, 0.99),
            total_p50_us.saturating_sub(o50 + c50)
        );
    }
}

/// Cyclone DDS's own round trip beside ours, when `ddsperf` is installed:
/// ping/pong at 100 Hz for 8 s in this network namespace.
fn ddsperf_round_trip() {
    let Ok(mut pong) = Command::new("ddsperf")
        .args(["-D", "10", "pong"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
    else {
        println!("ddsperf: not installed (Debian cyclonedds-tools): no Cyclone DDS round trip to compare");
        return;
    };
    let out = Command::new("ddsperf")
        .args(["-D", "8", "ping", "100Hz"])
        .stderr(Stdio::null())
        .output();
    let _ = pong.kill();
    let _ = pong.wait();
    let text = out
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default();
    // Lines: "... size 12 mean 95.5us min 64.4us 50% 95.8us 90% ... 99% 132.4us max ... cnt 97";
    // the first second is discovery, the rest are averaged by their medians.
    let field = |l: &str, key: &str| -> Option<f64> {
        let w: Vec<&str> = l.split_whitespace().collect();
        let i = w.iter().position(|x| *x == key)?;
        w.get(i + 1)?.trim_end_matches("us").parse().ok()
    };
    let rows: Vec<(f64, f64)> = text
        .lines()
        .filter(|l| l.contains(" size "))
        .skip(1)
        .filter_map(|l| Some((field(l, "50%")?, field(l, "99%")?)))
        .collect();
    if rows.is_empty() {
        println!("ddsperf: ran, but reported no round trip");
        return;
    }
    let n = rows.len() as f64;
    println!(
        "ddsperf (Cyclone DDS, C) ping/pong at 100 Hz right after, same namespace: round trip (two hops) p50 {:.0} us, p99 {:.0} us (mean over {} one-second reports)",
        rows.iter().map(|r| r.0).sum::<f64>() / n,
        rows.iter().map(|r| r.1).sum::<f64>() / n,
        rows.len()
    );
}
