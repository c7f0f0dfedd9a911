//! Supervision of the node processes: start, relay their output, notice a
//! death, restart (`--respawn`), stop.

use anyhow::{anyhow, bail, Context as _, Result};
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// When and how often a dead node is restarted (`--respawn`).
#[derive(Debug, Clone, Copy)]
pub(super) struct Respawn {
    pub(super) delay: Duration,
    pub(super) max: u32,
}

/// "exit code 3" or "signal 9 (SIGKILL)".
pub fn describe(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(s)) => match Signal::try_from(s) {
            Ok(sig) => format!("signal {s} ({})", sig.as_str()),
            Err(_) => format!("signal {s}"),
        },
        (None, None) => "an unknown status".into(),
    }
}

/// A running node, the last lines it wrote, and how to start it again.
pub(super) struct Proc {
    name: &'static str,
    child: Child,
    tail: Arc<Mutex<VecDeque<String>>>,
    bin_dir: PathBuf,
    args: Vec<String>,
    realtime: Option<u8>,
    /// Environment set for it (DDS Security).
    env: Vec<(&'static str, String)>,
    /// Restarted when it dies (`--respawn`, and not exempt).
    pub(super) respawn: Option<Respawn>,
    restarts: u32,
    /// Dead, to be started again at this instant.
    restart_at: Option<Instant>,
}

/// Prints each line of `r` as `[name] line` and keeps the last few.
fn relay(
    name: &'static str,
    r: impl std::io::Read + Send + 'static,
    tail: Arc<Mutex<VecDeque<String>>>,
) {
    std::thread::spawn(move || {
        for line in BufReader::new(r).lines().map_while(Result::ok) {
            let _ = writeln!(std::io::stderr().lock(), "[{name}] {line}");
            if let Ok(mut t) = tail.lock() {
                t.push_back(line);
                if t.len() > 5 {
                    t.pop_front();
                }
            }
        }
    });
}

pub(super) fn spawn(
    name: &'static str,
    bin_dir: &Path,
    args: &[String],
    realtime: Option<u8>,
    env: &[(&'static str, String)],
) -> Result<Proc> {
    let bin = bin_dir.join(name);
    if !bin.is_file() {
        bail!(
            "node executable {} not found (build the node set with `cargo build --release`)",
            bin.display()
        );
    }
    // chrt execs the node, so the child's PID is the node's.
    let mut cmd = match realtime {
        Some(prio) => {
            let mut c = Command::new("chrt");
            c.arg("-f").arg(prio.to_string()).arg(&bin);
            c
        }
        None => Command::new(&bin),
    };
    cmd.args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if std::env::var_os("ROS_DISTRO").is_none() {
        cmd.env("ROS_DISTRO", "jazzy");
    }
    cmd.env(wl_node::LAUNCHER_PID_ENV, std::process::id().to_string());
    if !env.is_empty() {
        // Each node in its own enclave, not one the launcher's caller named.
        cmd.env_remove("ROS_SECURITY_ENCLAVE_OVERRIDE");
        cmd.envs(env.iter().map(|(k, v)| (k, v)));
    }
    let mut child = cmd
        .spawn()
        .with_context(|| format!("cannot start {}", bin.display()))?;
    let tail = Arc::new(Mutex::new(VecDeque::new()));
    if let Some(o) = child.stdout.take() {
        relay(name, o, tail.clone());
    }
    if let Some(e) = child.stderr.take() {
        relay(name, e, tail.clone());
    }
    eprintln!("launch: started {name} (pid {})", child.id());
    Ok(Proc {
        name,
        child,
        tail,
        bin_dir: bin_dir.to_path_buf(),
        args: args.to_vec(),
        realtime,
        env: env.to_vec(),
        respawn: None,
        restarts: 0,
        restart_at: None,
    })
}

impl Proc {
    /// Starts the node again with the same arguments.
    fn restart(&mut self) -> Result<()> {
        let new = spawn(
            self.name,
            &self.bin_dir,
            &self.args,
            self.realtime,
            &self.env,
        )?;
        self.child = new.child;
        self.tail = new.tail;
        self.restarts += 1;
        self.restart_at = None;
        Ok(())
    }
}

/// Why `p` has exited, if it has: its status and last lines.
fn death(p: &mut Proc) -> Option<String> {
    let st = p.child.try_wait().ok()??;
    // Let the relay threads print its last lines first.
    std::thread::sleep(Duration::from_millis(100));
    let last = p
        .tail
        .lock()
        .map(|t| t.iter().cloned().collect::<Vec<_>>().join(" | "))
        .unwrap_or_default();
    Some(format!(
        "{} (pid {}) died: {}{}",
        p.name,
        p.child.id(),
        describe(st),
        if last.is_empty() {
            String::new()
        } else {
            format!("; its last lines: {last}")
        }
    ))
}

/// Looks after the nodes: one that has died is restarted when its policy
/// allows (reported on stderr), else the reason to stop them all.
pub(super) fn find_dead(procs: &mut [Proc]) -> Option<String> {
    for p in procs.iter_mut() {
        if let Some(at) = p.restart_at {
            if Instant::now() >= at {
                if let Err(e) = p.restart() {
                    return Some(format!("cannot restart {}: {e:#}", p.name));
                }
            }
            continue;
        }
        let Some(why) = death(p) else { continue };
        match p.respawn {
            Some(r) if p.restarts < r.max => {
                eprintln!(
                    "launch: {why}; restarting it in {:.1} s (restart {} of {})",
                    r.delay.as_secs_f64(),
                    p.restarts + 1,
                    r.max
                );
                p.restart_at = Some(Instant::now() + r.delay);
            }
            Some(r) => {
                return Some(format!(
                    "{why}; restarted {} times already (--respawn-max {})",
                    p.restarts, r.max
                ))
            }
            None => return Some(why),
        }
    }
    None
}

/// SIGINT to every node still running, then SIGKILL after 5 s.
pub(super) fn stop_all(procs: &mut [Proc]) {
    for p in procs.iter_mut() {
        if matches!(p.child.try_wait(), Ok(None)) {
            if let Ok(pid) = i32::try_from(p.child.id()) {
                let _ = kill(Pid::from_raw(pid), Signal::SIGINT);
            }
        }
    }
    let deadline = Instant::now() + Duration::from_secs(5);
    for p in procs.iter_mut() {
        loop {
            match p.child.try_wait() {
                Ok(Some(st)) => {
                    eprintln!("launch: {} stopped ({})", p.name, describe(st));
                    break;
                }
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                _ => {
                    eprintln!("launch: {} did not stop in 5 s; killing it", p.name);
                    let _ = p.child.kill();
                    let _ = p.child.wait();
                    break;
                }
            }
        }
    }
}

/// Waits for Ctrl-C/SIGTERM (Ok) or a node dying (Err).
pub(super) async fn supervise(procs: &mut [Proc]) -> Result<()> {
    let stop = wl_node::shutdown_signal();
    tokio::pin!(stop);
    let mut check = tokio::time::interval(Duration::from_millis(100));
    loop {
        tokio::select! {
            r = &mut stop => { r?; eprintln!("launch: stopping the node set"); return Ok(()); }
            _ = check.tick() => if let Some(why) = find_dead(procs) {
                return Err(anyhow!("{why}; stopping the others"));
            }
        }
    }
}
