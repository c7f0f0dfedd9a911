//! Several machines on one domain, each in its own namespace
//! (`launch --namespace /loaderN`, or `launch --fleet N`): each follows its own setpoint and
//! none reacts to another's topics. In lockstep, so each machine's trace
//! is compared with its batch run exactly, whatever the load.

// Helpers below panic on failure, as the tests they serve.
#![allow(clippy::unwrap_used)]

use crate::util::lockstep::{fresh_domain, wheel_loader, Logged, Table};

/// Three machines on one domain in lockstep: `launch --fleet 2 --namespace
/// /site` runs /site/loader1 and /site/loader2 at 8 km/h, and a launch of
/// its own runs /loader3 at 15 km/h, on level ground. Each trace is its own
/// scenario's batch run, byte for byte (a message of another machine taken
/// in would change it), and each launcher named its namespace; `record
/// --namespace /loader3` (for the whole run) records /loader3's topics under
/// their names there, and `bag-plot --namespace /loader3` draws that
/// machine's run from the bag.
#[test]
fn fleet_three_namespaced_machines_on_one_domain_follow_their_own_setpoints() {
    let base = std::env::temp_dir().join(format!("wl-fleet-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let domain = fresh_domain().to_string();
    // `record --namespace /loader3` for the whole run, stopped by SIGINT.
    let bag = base.join("bag3");
    let record = Logged::spawn(
        wheel_loader(&domain)
            .args(["record", "--namespace", "/loader3", "--out"])
            .arg(&bag),
    );
    std::thread::sleep(std::time::Duration::from_secs(1));
    let scenario = |name: &str, kmh: f64| {
        let scn = base.join(format!("{name}.yaml"));
        std::fs::write(
            &scn,
            format!(
                "name: {name}\nduration_s: 15\nmode: feedback_ff\nterrain:\n  segments:\n    - {{length_m: 200, slope_deg: 0}}\nsetpoint:\n  - {{t_s: 0, speed_kmh: {kmh}}}\n"
            ),
        )
        .unwrap();
        scn
    };
    // (launch options, scenario name, set speed, the machines: namespace and output directory)
    let launches = [
        (
            vec!["--fleet", "2", "--namespace", "/site"],
            "site",
            8.0,
            vec![
                ("/site/loader1", "site/loader1"),
                ("/site/loader2", "site/loader2"),
            ],
        ),
        (
            vec!["--namespace", "/loader3"],
            "loader3",
            15.0,
            vec![("/loader3", "loader3")],
        ),
    ];
    let mut runs = Vec::new();
    for (opts, name, kmh, machines) in launches {
        let scn = scenario(name, kmh);
        let child = Logged::spawn(
            wheel_loader(&domain)
                .args(["launch", "--lockstep"])
                .args(&opts)
                .arg("--scenario")
                .arg(&scn)
                .arg("--out")
                .arg(base.join(name)),
        );
        runs.push((name, kmh, machines, child));
    }
    for (name, kmh, machines, child) in runs {
        let (st, err) = child.finish();
        assert!(st.success(), "{name} failed:\n{err}");
        let batch = wheel_loader(&domain)
            .args(["simulate", "--quiet", "--out"])
            .arg(base.join(format!("{name}_batch")))
            .arg(base.join(format!("{name}.yaml")))
            .status()
            .unwrap();
        assert!(batch.success());
        let want =
            std::fs::read_to_string(base.join(format!("{name}_batch")).join("trace.csv")).unwrap();
        for (ns, dir) in machines {
            assert!(err.contains(&format!("namespace {ns}")), "{err}");
            let trace = std::fs::read_to_string(base.join(dir).join("trace.csv")).unwrap();
            let t = Table::parse(&trace);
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
                trace == want,
                "{ns}: the lockstep trace is not its batch run"
            );
        }
    }
    let st = std::process::Command::new("kill")
        .args(["-INT", &record.child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let (st, rec_log) = record.finish();
    assert!(st.success(), "record failed:\n{rec_log}");
    assert!(rec_log.contains("/loader3/plant_sim/sample"), "{rec_log}");
    // The namespaced bag holds /loader3's run, not the others'.
    let plot = wheel_loader(&domain)
        .args(["bag-plot", "--namespace", "/loader3", "--out"])
        .arg(base.join("plot3"))
        .arg(&bag)
        .output()
        .expect("bag-plot runs");
    let plot_log = String::from_utf8_lossy(&plot.stderr).to_string();
    assert!(plot.status.success(), "bag-plot failed:\n{plot_log}");
    let t = Table::parse(&std::fs::read_to_string(base.join("plot3/trace.csv")).unwrap());
    let sp = t.col("setpoint_mps");
    // A recorder the plant does not wait for may miss samples of a lockstep
    // run, which outpaces it; those it has are the machine's own.
    assert!(t.rows.len() > 100, "{} samples in the bag", t.rows.len());
    assert!(
        t.rows.iter().all(|r| (3.6 * r[sp] - 15.0).abs() < 1e-9),
        "the bag carries another machine's setpoint"
    );
    let _ = std::fs::remove_dir_all(&base);
}
