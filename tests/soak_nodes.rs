//! The seeded soak through the four nodes in lockstep (`launch
//! --lockstep`), held to the batch soak.

use crate::util::config;
use crate::util::lockstep::{differences, launch_lockstep, wheel_loader_bin, Table};
use crate::util::soak::{env_or, run_logged, soak_checks, soak_scenario};

/// The same soak through the four nodes in lockstep (`launch --lockstep`):
/// the same checks on its `trace.csv`, and the batch run's trace to the
/// bit (but the feed-forward and stroke command's last bits, as in
/// `conventions_lockstep_*`; here every column within 1e-9, see below). CI runs 120 simulated seconds;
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
    // The pitch travels as an /odom quaternion, so the feed-forward and the
    // stroke command differ from the batch run in their last bits (the
    // conventions lockstep runs, without faults, stay exact but for ff_term
    // and stroke_cmd within 1e-12). In this soak those bits reach the plant
    // since 8c636d2 (braking on descents: the engine's drag curve and the
    // braking-aware inverse): the exact comparison passes at 8c636d2^ and
    // fails at 8c636d2 with 4.6e-12 on the stroke command (9.8e-13 on the
    // stroke, 4.7e-5 Pa on the pressure, measured later). It is not the
    // resume's re-seeding (e136f72): with it switched off the same 4.6e-12.
    // Which term of 8c636d2 carries the bits on is not established. So here
    // every column is held to 1e-9 of its scale (its largest value; Pa
    // columns are 1e7); a real mismatch (a sample paired with the wrong
    // state) is 1e-6 or more of the column's scale.
    for (col, d) in &diff {
        let i = batch.col(col);
        let scale = batch.rows.iter().fold(1.0f64, |m, r| m.max(r[i].abs()));
        assert!(
            *d <= 1e-9 * scale,
            "{col} differs from the batch run by {d} (scale {scale})"
        );
    }
    eprintln!(
        "soak through the node set, seed {seed}: {duration_s} s simulated in {wall_s:.1} s wall ({}); {}; vs batch {diff:?}",
        bin.display(),
        report.line(&scn)
    );
    assert!(
        report.counts.len() == 4,
        "every kind injected: {:?}",
        report.counts
    );
    let _ = std::fs::remove_dir_all(&dir);
}
