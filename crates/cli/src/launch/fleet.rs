//! `launch --fleet N`: N machines on one domain, each a launch of its own
//! in the namespace `NS/loader1` … `NS/loaderN` (NS from `--namespace`,
//! `/` by default), so each follows its own `cmd_vel` and none hears
//! another's topics. With `--scenario` every machine drives the same
//! scenario and writes its outputs to `OUT/loaderK` (OUT from `--out`, else
//! `out/<scenario name>`); machines with different scenarios are separate
//! launches with `--namespace`. `--foxglove` serves the whole graph from
//! the first machine's launch. One machine failing stops the others, as one
//! node failing stops a launch.

use super::supervise::describe;
use super::Args;
use anyhow::{bail, Context as _, Result};
use nix::sys::signal::{kill, Signal};
use nix::unistd::Pid;
use std::ffi::OsString;
use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

/// Most machines one launch starts: a 2-core machine runs about four
/// (docs/machines.md); more is allowed for bigger ones, within reason.
pub(super) const MAX_FLEET: u16 = 64;

/// The namespace of machine `k` (1-based) under `ns`.
pub(super) fn member_namespace(ns: &str, k: u16) -> String {
    format!("{}/loader{k}", ns.trim_end_matches('/'))
}

/// The command line of one machine: the fleet's own without the options
/// the fleet sets per machine (`--fleet`, `--namespace`, `--out`, and
/// `--foxglove` past the first).
pub(super) fn member_args(argv: &[OsString], keep_foxglove: bool) -> Vec<OsString> {
    // Options with a value; `--foxglove` takes one optionally (ADDR:PORT).
    let valued = ["--fleet", "--namespace", "--out"];
    let mut out = Vec::new();
    let mut it = argv.iter().peekable();
    while let Some(a) = it.next() {
        let s = a.to_string_lossy();
        if valued.iter().any(|v| s == *v) {
            it.next();
            continue;
        }
        if valued.iter().any(|v| s.starts_with(&format!("{v}="))) {
            continue;
        }
        if !keep_foxglove && (s == "--foxglove" || s.starts_with("--foxglove=")) {
            if s == "--foxglove"
                && it
                    .peek()
                    .is_some_and(|n| !n.to_string_lossy().starts_with('-'))
            {
                it.next();
            }
            continue;
        }
        out.push(a.clone());
    }
    out
}

/// Runs the fleet; `argv` is this launch's command line after the program.
pub(super) async fn run_fleet(a: &Args, n: u16, argv: &[OsString]) -> Result<()> {
    let exe = std::env::current_exe().context("cannot find the wheel-loader executable")?;
    let out_base = match &a.scenario {
        Some(s) => {
            let params = std::path::absolute(&a.params_file)
                .with_context(|| format!("bad path {}", a.params_file.display()))?;
            let setup = crate::simulate::setup(s, &params, None, None)?;
            Some(
                a.out
                    .clone()
                    .unwrap_or_else(|| PathBuf::from("out").join(&setup.scenario.name)),
            )
        }
        None => None,
    };
    eprintln!(
        "launch: a fleet of {n} machines on ROS_DOMAIN_ID {}, namespaces {} … {}",
        wl_node::domain_id()?,
        member_namespace(&a.namespace, 1),
        member_namespace(&a.namespace, n)
    );
    let mut members: Vec<(String, Child)> = Vec::new();
    for k in 1..=n {
        let ns = member_namespace(&a.namespace, k);
        let mut cmd = Command::new(&exe);
        cmd.args(member_args(argv, k == 1))
            .args(["--namespace", &ns])
            .env(wl_node::LAUNCHER_PID_ENV, std::process::id().to_string())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        if let Some(base) = &out_base {
            cmd.arg("--out").arg(base.join(format!("loader{k}")));
        }
        match cmd.spawn() {
            Ok(mut child) => {
                let tag = ns.trim_start_matches('/').to_owned();
                for r in [
                    child
                        .stdout
                        .take()
                        .map(|o| Box::new(o) as Box<dyn std::io::Read + Send>),
                    child
                        .stderr
                        .take()
                        .map(|e| Box::new(e) as Box<dyn std::io::Read + Send>),
                ]
                .into_iter()
                .flatten()
                {
                    relay(tag.clone(), r);
                }
                members.push((ns, child));
            }
            Err(e) => {
                stop(&mut members);
                return Err(e).with_context(|| format!("cannot start {}", exe.display()));
            }
        }
    }
    let outcome = supervise(&mut members).await;
    if let (Ok(()), Some(base)) = (&outcome, &out_base) {
        eprintln!(
            "launch: the fleet's outputs are in {}/loader1 … loader{n}",
            base.display()
        );
    }
    outcome
}

/// Prints each line of `r` as `[tag] line`.
fn relay(tag: String, r: Box<dyn std::io::Read + Send>) {
    std::thread::spawn(move || {
        for line in BufReader::new(r).lines().map_while(Result::ok) {
            let _ = writeln!(std::io::stderr().lock(), "[{tag}] {line}");
        }
    });
}

/// Asks every machine still running to stop (SIGINT, as Ctrl-C does).
fn stop(members: &mut [(String, Child)]) {
    for (_, c) in members.iter_mut() {
        if matches!(c.try_wait(), Ok(None)) {
            if let Ok(pid) = i32::try_from(c.id()) {
                let _ = kill(Pid::from_raw(pid), Signal::SIGINT);
            }
        }
    }
}

/// Waits for every machine; the first failure (or Ctrl-C / SIGTERM) stops
/// the others. Ok only when all ended well.
async fn supervise(members: &mut [(String, Child)]) -> Result<()> {
    let signal = wl_node::shutdown_signal();
    tokio::pin!(signal);
    let mut stopping = false;
    let mut failed: Vec<String> = Vec::new();
    let mut done = vec![false; members.len()];
    while done.iter().any(|d| !d) {
        tokio::select! {
            _ = &mut signal, if !stopping => {
                eprintln!("launch: stopping the fleet");
                stopping = true;
                stop(members);
            }
            _ = tokio::time::sleep(Duration::from_millis(100)) => {}
        }
        for (i, (ns, c)) in members.iter_mut().enumerate() {
            if done[i] {
                continue;
            }
            match c.try_wait() {
                Ok(Some(st)) => {
                    done[i] = true;
                    if !st.success() {
                        failed.push(format!("{ns}: {}", describe(st)));
                    }
                }
                Ok(None) => {}
                Err(e) => {
                    done[i] = true;
                    failed.push(format!("{ns}: cannot be waited for: {e}"));
                }
            }
        }
        if !failed.is_empty() && !stopping {
            eprintln!("launch: {} failed; stopping the fleet", failed.join(", "));
            stopping = true;
            stop(members);
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        bail!("the fleet did not end well: {}", failed.join("; "))
    }
}

/// Refuses what a fleet cannot do.
pub(super) fn check(a: &Args, n: u16) -> Result<()> {
    if n == 0 || n > MAX_FLEET {
        bail!("--fleet {n}: between 1 and {MAX_FLEET} machines");
    }
    if a.cmd_vel_bag.is_some() {
        bail!(
            "--fleet with --cmd-vel-bag: a bag's /cmd_vel drives one machine; replay it into one \
             launch with --namespace"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn os(v: &[&str]) -> Vec<OsString> {
        v.iter().map(OsString::from).collect()
    }

    #[test]
    fn members_get_their_own_namespace_and_the_rest_of_the_command_line() {
        assert_eq!(member_namespace("/", 2), "/loader2");
        assert_eq!(member_namespace("/site", 1), "/site/loader1");
        let argv = os(&[
            "launch",
            "--fleet",
            "3",
            "--lockstep",
            "--namespace=/site",
            "--out",
            "o",
            "--foxglove",
            "--scenario",
            "s.yaml",
        ]);
        assert_eq!(
            member_args(&argv, true),
            os(&["launch", "--lockstep", "--foxglove", "--scenario", "s.yaml"])
        );
        assert_eq!(
            member_args(&argv, false),
            os(&["launch", "--lockstep", "--scenario", "s.yaml"])
        );
        let with_addr = os(&["launch", "--foxglove", "127.0.0.1:9000", "--fleet=2"]);
        assert_eq!(member_args(&with_addr, false), os(&["launch"]));
    }
}
