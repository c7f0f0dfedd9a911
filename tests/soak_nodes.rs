//! The seeded soak through the four nodes in lockstep (`launch
//! --lockstep`), held to the batch soak.

use crate::util::config;
use crate::util::lockstep::{
    assert_bit_for_bit, differences, launch_lockstep, wheel_loader_bin, Table,
};
use crate::util::soak::{env_or, run_logged, soak_checks, soak_scenario};

/// The same soak through the four nodes in lockstep (`launch --lockstep`):
/// the same checks on its `trace.csv`, and the batch run's trace to the
/// bit, every column, as in `conventions_lockstep_*`. CI runs 120 simulated seconds;
/// `WL_SOAK_NODES_S` sets the length, `WL_SOAK_BIN` another `wheel-loader`
/// (e.g. `target/release/wheel-loader`, its nodes beside it).
#[test]
fn safety_soak_through_the_node_set_in_lockstep_equals_the_batch_soak() {
    let duration_s: f64 = env_or("WL_SOAK_NODES_S", 120.0);
    let (seed, text, scn) = soak_scenario(duration_s);
    let c = config();
    let dir = std::env::temp_dir().join(format!("wl-soak-nodes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let path = dir.join("soak.yaml");
    std::fs::write(&path, &text).expect("scenario written");
    let bin =
        std::env::var_os("WL_SOAK_BIN").map_or_else(wheel_loader_bin, std::path::PathBuf::from);
    let wall = std::time::Instant::now();
    let nodes = Table::parse(&launch_lockstep(&bin, &path, &dir.join("out")));
    let wall_s = wall.elapsed().as_secs_f64();
    let report = soak_checks(&scn, &nodes, &c.cruise.params.guard, c.cruise.period_s);
    let batch = Table::from_trace(&run_logged(&scn, &c, scn.mode).0);
    let diff = differences(&nodes, &batch);
    // Bit for bit, every column: the pitch travels as an /odom quaternion
    // and the batch run reads it through the same round trip
    // (wl_attitude::grade_read). Before it did, the quaternion's last bits
    // reached the plant here since 8c636d2 (braking on descents): 4.6e-12
    // on the stroke command, 4.7e-5 Pa on the pressure, so this soak was
    // held to 1e-9 of each column's scale.
    eprintln!(
        "soak through the node set, seed {seed}: {duration_s} s simulated in {wall_s:.1} s wall ({}); {}; vs batch {diff:?}",
        bin.display(),
        report.line(&scn)
    );
    assert_bit_for_bit("the soak through the node set", &diff);
    assert!(
        report.counts.len() == 4,
        "every kind injected: {:?}",
        report.counts
    );
    let _ = std::fs::remove_dir_all(&dir);
}
