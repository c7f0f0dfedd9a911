//! Runs through the node set in lockstep (`wheel-loader launch --lockstep`)
//! and the trace tables they are checked and compared on.

// Helpers below panic on failure, as the tests they serve.
#![allow(clippy::unwrap_used)]

use super::root;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use wl_sim::Trace;

pub use super::fresh_domain;

/// The `wheel-loader` the tests built (its node executables beside it).
pub fn wheel_loader_bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_wheel-loader"))
}

/// `wheel-loader` from the workspace root on ROS_DOMAIN_ID `domain`.
pub fn wheel_loader(domain: &str) -> Command {
    let mut c = Command::new(wheel_loader_bin());
    c.current_dir(root()).env("ROS_DOMAIN_ID", domain);
    c
}

/// A child whose stderr is drained on a thread as it runs, so a full pipe
/// cannot stall it while the test waits on something else.
pub struct Logged {
    /// The process.
    pub child: std::process::Child,
    log: Option<std::thread::JoinHandle<String>>,
}

impl Logged {
    /// Starts `cmd` (stdin and stdout null, stderr kept).
    pub fn spawn(cmd: &mut Command) -> Self {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the command starts");
        let mut e = child.stderr.take().unwrap();
        let log = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = e.read_to_string(&mut s);
            s
        });
        Self {
            child,
            log: Some(log),
        }
    }

    /// Waits for the end; its status and everything it wrote to stderr.
    pub fn finish(mut self) -> (std::process::ExitStatus, String) {
        let st = self.child.wait().unwrap();
        let log = self
            .log
            .take()
            .map(|h| h.join().unwrap())
            .unwrap_or_default();
        (st, log)
    }
}

/// `<bin> launch --lockstep --scenario <scenario> --out <out>`, run to
/// its end; the `trace.csv` it wrote. `bin` is a `wheel-loader` whose
/// directory holds the node executables.
pub fn launch_lockstep(bin: &Path, scenario: &Path, out: &Path) -> String {
    launch_lockstep_with(bin, scenario, out, &[])
}

/// [`launch_lockstep`] with more `launch` options (`--composed`).
pub fn launch_lockstep_with(bin: &Path, scenario: &Path, out: &Path, extra: &[&str]) -> String {
    let _ = std::fs::remove_dir_all(out);
    let mut child = Command::new(bin)
        .current_dir(root())
        .args(["launch", "--lockstep"])
        .args(extra)
        .arg("--scenario")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .env("ROS_DOMAIN_ID", fresh_domain().to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("launch starts");
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    let st = child.wait().unwrap();
    assert!(
        st.success(),
        "launch --lockstep {} failed:\n{err}",
        scenario.display()
    );
    std::fs::read_to_string(out.join("trace.csv")).unwrap()
}

/// The batch trace of the shipped scenario `name`, as `simulate` writes it.
pub fn batch_trace(name: &str) -> Table {
    let scn = super::scenario(name);
    Table::from_trace(&super::run_with(&scn, &super::config(), scn.mode))
}

/// A trace as named columns of numbers: `trace.csv` read back, or a
/// batch trace laid out as `trace.csv` lays it out.
pub struct Table {
    /// Column names, as in the header.
    pub cols: Vec<String>,
    /// Rows, one per sample.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// Parses `trace.csv` text.
    pub fn parse(text: &str) -> Self {
        let mut lines = text.lines();
        let cols = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        Self { cols, rows }
    }

    /// The batch trace as `trace.csv` would hold it (the same code).
    pub fn from_trace(t: &Trace) -> Self {
        Self {
            cols: wl_sim::trace::columns(),
            rows: t.samples.iter().map(wl_sim::trace::row).collect(),
        }
    }

    /// Index of the column `name`.
    pub fn col(&self, name: &str) -> usize {
        self.cols
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
}

/// Holds a lockstep run through DDS to the batch run it differs from by
/// `diff` ([`differences`]): bit for bit, in every column. The pitch
/// travels to the controller as an `/odom` quaternion, and the batch run
/// reads it through the same round trip (`wl_attitude::grade_read`, with
/// the machine's heading), so no last bits are left to tolerate: any
/// difference is a real one (a sample paired with the wrong state, a round
/// trip skipped; before the batch took the round trip, the exact inverse
/// carried the quaternion's bits on to 1e-12..3e-12 of a column's scale).
pub fn assert_bit_for_bit(what: &str, diff: &[(String, f64)]) {
    assert!(
        diff.is_empty(),
        "{what}: differs from the batch run in {diff:?} (column, largest difference); bit for bit expected"
    );
}

/// Columns that differ between two tables (bit for bit, as the CSV text
/// would), with the largest difference.
pub fn differences(a: &Table, b: &Table) -> Vec<(String, f64)> {
    assert_eq!(a.rows.len(), b.rows.len(), "row counts");
    assert_eq!(a.cols, b.cols, "columns");
    let mut out: Vec<(String, f64)> = Vec::new();
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        for (j, (x, y)) in ra.iter().zip(rb).enumerate() {
            if x.to_bits() != y.to_bits() {
                let d = (x - y).abs();
                let d = if d.is_nan() { f64::INFINITY } else { d };
                match out.iter_mut().find(|(c, _)| *c == a.cols[j]) {
                    Some(e) => e.1 = e.1.max(d),
                    None => out.push((a.cols[j].clone(), d)),
                }
            }
        }
    }
    out
}
