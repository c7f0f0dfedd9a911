//! Several machines on one domain, each in its own namespace
//! (`launch --namespace /loaderN`): each follows its own setpoint and
//! none reacts to another's topics. Wall clock, so checked with margins
//! that hold at load 20 on 2 cores (two node sets of four processes each).

// Helpers below panic on failure, as the tests they serve.
#![allow(clippy::unwrap_used)]

use crate::util::lockstep::{fresh_domain, wheel_loader_bin, Table};
use crate::util::root;
use std::io::Read;
use std::process::{Command, Stdio};

/// Two machines, /loader1 at 8 km/h and /loader2 at 15 km/h on level
/// ground, launched side by side on one domain: each trace is complete,
/// each machine ends within 1 km/h of its own setpoint (not the other's),
/// and each launcher named its namespace; `record --namespace /loader2`
/// records /loader2's topics under their names there, and `bag-plot
/// --namespace /loader2` draws that machine's run from the bag.
#[test]
fn fleet_two_namespaced_machines_on_one_domain_follow_their_own_setpoints() {
    let base = std::env::temp_dir().join(format!("wl-fleet-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let domain = fresh_domain().to_string();
    let machines = [("/loader1", 8.0), ("/loader2", 15.0)];
    let mut runs = Vec::new();
    for (ns, kmh) in machines {
        let name = ns.trim_start_matches('/');
        let scn = base.join(format!("{name}.yaml"));
        std::fs::write(
            &scn,
            format!(
                "name: {name}\nduration_s: 15\nmode: feedback_ff\nterrain:\n  segments:\n    - {{length_m: 200, slope_deg: 0}}\nsetpoint:\n  - {{t_s: 0, speed_kmh: {kmh}}}\n"
            ),
        )
        .unwrap();
        let child = Command::new(wheel_loader_bin())
            .current_dir(root())
            .args(["launch", "--namespace", ns, "--scenario"])
            .arg(&scn)
            .arg("--out")
            .arg(base.join(name))
            .env("ROS_DOMAIN_ID", &domain)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("launch starts");
        runs.push((ns, kmh, child));
    }
    // Drained as they run, so a full pipe cannot stall one of them.
    let logs: Vec<_> = runs
        .iter_mut()
        .map(|(_, _, c)| {
            let mut e = c.stderr.take().unwrap();
            std::thread::spawn(move || {
                let mut s = String::new();
                let _ = e.read_to_string(&mut s);
                s
            })
        })
        .collect();
    // `record --namespace /loader2` beside them, for 6 s of the run.
    let bag = base.join("bag2");
    let record = Command::new(wheel_loader_bin())
        .current_dir(root())
        .args([
            "record",
            "--namespace",
            "/loader2",
            "--duration",
            "6",
            "--out",
        ])
        .arg(&bag)
        .env("ROS_DOMAIN_ID", &domain)
        .stdin(Stdio::null())
        .output()
        .expect("record runs");
    let rec_log = String::from_utf8_lossy(&record.stderr).to_string();
    assert!(record.status.success(), "record failed:\n{rec_log}");
    assert!(rec_log.contains("/loader2/plant_sim/sample"), "{rec_log}");
    for ((ns, kmh, mut child), log) in runs.into_iter().zip(logs) {
        let st = child.wait().unwrap();
        let err = log.join().unwrap();
        assert!(st.success(), "{ns} failed:\n{err}");
        assert!(err.contains(&format!("namespace {ns}")), "{err}");
        let name = ns.trim_start_matches('/');
        let t = Table::parse(&std::fs::read_to_string(base.join(name).join("trace.csv")).unwrap());
        assert_eq!(t.rows.len(), 1500, "{ns}: samples recorded");
        let (v, sp) = (t.col("speed_mps"), t.col("setpoint_mps"));
        let last = t.rows.last().unwrap();
        eprintln!(
            "{ns}: {:.2} km/h at the end, setpoint {:.2} km/h",
            3.6 * last[v],
            3.6 * last[sp]
        );
        assert!(
            (3.6 * last[sp] - kmh).abs() < 1e-9,
            "{ns}: its own setpoint"
        );
        assert!(
            (3.6 * last[v] - kmh).abs() < 1.0,
            "{ns} ended at {:.2} km/h, not its {kmh} km/h:\n{err}",
            3.6 * last[v]
        );
    }
    // The namespaced bag holds /loader2's run, not /loader1's.
    let plot = Command::new(wheel_loader_bin())
        .current_dir(root())
        .args(["bag-plot", "--namespace", "/loader2", "--out"])
        .arg(base.join("plot2"))
        .arg(&bag)
        .output()
        .expect("bag-plot runs");
    let plot_log = String::from_utf8_lossy(&plot.stderr).to_string();
    assert!(plot.status.success(), "bag-plot failed:\n{plot_log}");
    let t = Table::parse(&std::fs::read_to_string(base.join("plot2/trace.csv")).unwrap());
    let sp = t.col("setpoint_mps");
    assert!(t.rows.len() > 100, "{} samples in the bag", t.rows.len());
    assert!(
        t.rows.iter().all(|r| (3.6 * r[sp] - 15.0).abs() < 1e-9),
        "the bag carries another machine's setpoint"
    );
    let _ = std::fs::remove_dir_all(&base);
}
