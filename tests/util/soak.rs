//! The control stack run with its fault log, and the seeded soak's
//! scenario and checks, shared by tests/safety.rs (batch) and
//! tests/soak_nodes.rs (the node set in lockstep, `dds` target).

use super::lockstep::Table;
use wl_control::{Fault, Faults, GuardParams};
use wl_model::units::rad_s_to_rpm;
use wl_model::PlantParams;
use wl_params::MachineConfig;
use wl_sim::{ControlStack, FaultKind, Injected, Mode, Scenario, Timing, Trace};

/// Runs `scn` through the control stack in `mode`, with its fault log.
pub fn run_logged(scn: &Scenario, c: &MachineConfig, mode: Mode) -> (Trace, Vec<(f64, Faults)>) {
    run_on(scn, c, &c.plant.plant, mode)
}

pub fn timing(c: &MachineConfig) -> Timing {
    Timing {
        step_s: c.plant.step_s,
        control_period_s: c.cruise.period_s,
    }
}

pub fn stack(c: &MachineConfig, mode: Mode) -> ControlStack {
    ControlStack::new(
        mode,
        &c.plant.plant,
        &c.optimizer.params,
        &c.cruise.params,
        c.cruise.period_s,
    )
}

/// Like [`run_logged`] with the world on `machine` while the controller
/// still believes `c`'s machine (a machine that differs from its model).
pub fn run_on(
    scn: &Scenario,
    c: &MachineConfig,
    machine: &PlantParams,
    mode: Mode,
) -> (Trace, Vec<(f64, Faults)>) {
    let mut s = stack(c, mode);
    let trace = wl_sim::run(scn, machine, timing(c), &mut s, &mut |_| {});
    (trace, s.fault_log().to_vec())
}

/// What a soak found, for its report line.
pub struct SoakReport {
    /// Injected faults long enough to count, reported, by kind.
    pub counts: std::collections::BTreeMap<&'static str, usize>,
    /// How often each physical fault was raised.
    pub physical: Vec<(&'static str, usize)>,
    /// Worst relative residual of line A's flow balance.
    pub worst_flow: f64,
    /// Highest engine speed, rpm.
    pub max_rpm: f64,
    /// Distance driven.
    pub distance_m: f64,
    /// The guards' reports as read from the trace: (tick time, faults from then on).
    pub log: Vec<(f64, Faults)>,
}

/// The soak's checks, on a trace as `trace.csv` holds it (the batch run's
/// or the node set's): no value goes non-finite, the engine never stalls,
/// line A's flows balance at every sample, the relief and brake energies never fall,
/// every engine speed above the hold speed is reported as an overspeed
/// (unless the controller is blind), every injected fault long enough to
/// count is reported inside its window, and the input faults are reported
/// only around their windows. The reports come from the trace's
/// `faults_reported` (a sample carries the command, and so the report, of
/// the tick before it).
pub fn soak_checks(scn: &Scenario, t: &Table, g: &GuardParams, tick: f64) -> SoakReport {
    let col = |n: &str| t.col(n);
    let (c_t, c_rpm, c_stall, c_relief_e, c_rep, c_dist) = (
        col("t_s"),
        col("engine_speed_rad_s"),
        col("engine_stalled"),
        col("relief_energy_j"),
        col("faults_reported"),
        col("distance_m"),
    );
    let c_brake_e = col("brake_energy_j");
    let flows = [
        "q_pump_m3_s",
        "q_motors_m3_s",
        "q_leak_a_m3_s",
        "q_relief_a_m3_s",
        "q_charge_a_m3_s",
        "q_compress_a_m3_s",
    ]
    .map(col);
    let mut log: Vec<(f64, Faults)> = Vec::new();
    for r in &t.rows {
        let f = Faults::from_bits(r[c_rep] as u16);
        if log.last().is_none_or(|l| l.1 != f) {
            // The tick's time (t_s, a sum of steps, drifts by rounding).
            log.push((((r[c_t] - tick) / tick).round() * tick, f));
        }
    }
    let mut worst = 0.0f64;
    for w in t.rows.windows(2) {
        let (r, x_t) = (&w[1], w[1][c_t]);
        if let Some(j) = r.iter().position(|v| !v.is_finite()) {
            panic!("{} is {} at {x_t}", t.cols[j], r[j]);
        }
        assert!(r[c_stall] == 0.0, "stalled at {x_t}");
        // Above the hold speed the guard reports it (unless it is blind).
        let blind = scn.faults.iter().any(|w| {
            w.kind == FaultKind::StateLoss && x_t >= w.from_s - tick && x_t <= w.to_s + 2.0 * tick
        });
        if r[c_rpm] > g.overspeed_hold_rad_s && !blind {
            assert!(
                active(&log, Fault::Overspeed, x_t - tick),
                "overspeed unreported at {x_t}"
            );
        }
        // Line A: pump = motors + leakage + relief − charge + compression.
        let [pump, motors, leak, relief, charge, compress] = flows.map(|j| r[j]);
        let residual = pump - motors - leak - relief + charge - compress;
        worst = worst.max(residual.abs() / pump.abs().max(motors.abs()).max(1e-4));
        // Energy: the relief and the brakes only ever dissipate.
        assert!(
            r[c_relief_e] >= w[0][c_relief_e],
            "relief energy fell at {x_t}"
        );
        assert!(
            r[c_brake_e] >= w[0][c_brake_e],
            "brake energy fell at {x_t}"
        );
    }
    assert!(worst < 1e-9, "worst flow-balance residual {worst}");

    // Every injected fault long enough to be one was reported during its
    // window; and the input faults were reported only around windows.
    let mut counts = std::collections::BTreeMap::new();
    for w in &scn.faults {
        let (fault, delay) = match w.kind {
            FaultKind::ImuDropout => (Fault::ImuStale, g.imu_timeout_s),
            FaultKind::SetpointLoss => (Fault::Deadman, g.deadman_timeout_s),
            FaultKind::SetpointInvalid => (Fault::SetpointRejected, 0.0),
            FaultKind::StateLoss => (Fault::StateLost, g.state_timeout_s),
        };
        if w.to_s - w.from_s <= delay + 2.0 * tick {
            continue;
        }
        let seen = ((w.from_s / tick) as u64..(w.to_s / tick) as u64)
            .any(|k| active(&log, fault, k as f64 * tick));
        assert!(
            seen,
            "{} at {}..{} not reported",
            w.kind.name(),
            w.from_s,
            w.to_s
        );
        *counts.entry(w.kind.name()).or_insert(0) += 1;
    }
    let covered = |kinds: &[FaultKind], t: f64, delay: f64| {
        scn.faults.iter().any(|w| {
            kinds.contains(&w.kind)
                && t >= w.from_s + delay - 2.0 * tick
                && t <= w.to_s + 2.0 * tick
        })
    };
    for (t, f) in &log {
        if f.has(Fault::ImuStale) {
            assert!(
                covered(&[FaultKind::ImuDropout], *t, g.imu_timeout_s),
                "imu_stale at {t}"
            );
        }
        if f.has(Fault::StateLost) {
            assert!(
                covered(&[FaultKind::StateLoss], *t, g.state_timeout_s),
                "state_lost at {t}"
            );
        }
        if f.has(Fault::Deadman) {
            let k = [FaultKind::SetpointLoss, FaultKind::SetpointInvalid];
            assert!(covered(&k, *t, g.deadman_timeout_s), "deadman at {t}");
        }
        if f.has(Fault::SetpointRejected) {
            assert!(
                covered(&[FaultKind::SetpointInvalid], *t, 0.0),
                "rejected at {t}"
            );
        }
    }
    // The trace also shows which windows were open (t_s, the plant's sum
    // of steps, may sit a rounding off the world's steps × step at an edge).
    let c_inj = col("faults_injected");
    for r in &t.rows {
        let edge = |e: f64| (e - r[c_t]).abs() < 1e-6;
        if scn.faults.iter().any(|w| edge(w.from_s) || edge(w.to_s)) {
            continue;
        }
        let open = Injected::from_bits(r[c_inj] as u8);
        for k in FaultKind::ALL {
            let want = scn.faults.iter().any(|w| w.kind == k && w.active(r[c_t]));
            assert_eq!(open.has(k), want, "{} at {}", k.name(), r[c_t]);
        }
    }
    let physical = [Fault::EngineDroop, Fault::ReliefOpen, Fault::Overspeed]
        .iter()
        .map(|f| (f.name(), raised(&log, *f).len()))
        .collect();
    SoakReport {
        counts,
        physical,
        worst_flow: worst,
        max_rpm: t
            .rows
            .iter()
            .map(|r| rad_s_to_rpm(r[c_rpm]))
            .fold(0.0, f64::max),
        distance_m: t.rows.last().map_or(0.0, |r| r[c_dist]),
        log,
    }
}

impl SoakReport {
    /// One line for the log.
    pub fn line(&self, scn: &Scenario) -> String {
        format!(
            "{} faults injected, reported: {:?}; physical faults raised: {:?}; worst flow residual {:.1e}; \
             engine max {:.0} rpm; distance {:.0} m",
            scn.faults.len(),
            self.counts,
            self.physical,
            self.worst_flow,
            self.max_rpm,
            self.distance_m
        )
    }
}

/// An environment variable's value, else `default`.
pub fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The soak scenario of `WL_SOAK_SEED` (default 7), `duration_s` long.
pub fn soak_scenario(duration_s: f64) -> (u64, String, Scenario) {
    let seed: u64 = env_or("WL_SOAK_SEED", 7);
    let text = wl_sim::soak::random_scenario(seed, duration_s);
    let scn = Scenario::parse(&text, "soak.yaml").expect("soak scenario parses");
    (seed, text, scn)
}

/// Is `f` active at `t_s` according to the log?
pub fn active(log: &[(f64, Faults)], f: Fault, t_s: f64) -> bool {
    log.iter()
        .rev()
        .find(|(t, _)| *t <= t_s + 1e-9)
        .is_some_and(|(_, fs)| fs.has(f))
}

/// Times at which `f` was raised (inactive → active).
pub fn raised(log: &[(f64, Faults)], f: Fault) -> Vec<f64> {
    let mut prev = false;
    let mut out = Vec::new();
    for (t, fs) in log {
        if fs.has(f) && !prev {
            out.push(*t);
        }
        prev = fs.has(f);
    }
    out
}
