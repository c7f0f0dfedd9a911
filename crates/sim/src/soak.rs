//! The soak's random scenario (docs/safety.md "Soak"): seeded setpoint
//! steps, terrain and fault windows, as scenario YAML, so the batch soak,
//! the soak through the node set (`launch --lockstep`) and a user
//! (`wheel-loader soak-scenario`) run the very same schedule.
//!
//! The numbers come from the seed's [`SplitMix64`] sequence, so a seed
//! gives the same scenario on every machine.

use crate::rng::SplitMix64;

/// The fault kinds, in the order their windows cycle through.
const KINDS: [&str; 4] = [
    "imu_dropout",
    "setpoint_loss",
    "setpoint_invalid",
    "state_loss",
];

/// Values a `setpoint_invalid` window sends, km/h (outside −25..25 or not finite).
const BAD_SETPOINTS_KMH: [&str; 5] = [".nan", ".inf", "-.inf", "80", "-40"];

/// A seeded random scenario of `duration_s`, as YAML:
///
/// - terrain segments of 10-150 m from 5° down to 10° up (the thesis's
///   ramp; from standstill the machine cannot start much above 11°; the
///   descents stop at 5° as they did before the engine's drag curve and
///   the service brake held steeper ones: docs/safety.md), 7 km an hour
///   (it travels at most 25 km/h);
/// - a setpoint step to 0..25 km/h every 5-45 s;
/// - from 5-25 s on, a fault window of 0.3-6.3 s every 2-32 s after the
///   last one ended, none in the last 10 s; the kinds take turns in a
///   shuffled order, so every four windows hold each kind once.
///
/// The output period is the control period's 10 ms, so every tick's
/// reported faults reach the trace.
pub fn random_scenario(seed: u64, duration_s: f64) -> String {
    let mut rng = SplitMix64::new(seed);
    let mut y = format!(
        "name: soak_{seed}\ndescription: random setpoints, terrain and faults (wl_sim::soak, seed {seed})\n\
         duration_s: {duration_s}\noutput_period_s: 0.01\nterrain:\n  segments:\n"
    );
    let mut s = 0.0;
    while s < duration_s * 7.0 {
        let len = 10.0 + 140.0 * rng.unit();
        let slope = -5.0 + 15.0 * rng.unit();
        y += &format!("    - {{length_m: {len:.1}, slope_deg: {slope:.2}}}\n");
        s += len;
    }
    y += "setpoint:\n";
    let mut t = 0.0;
    while t < duration_s {
        y += &format!("  - {{t_s: {t:.2}, speed_kmh: {:.2}}}\n", 25.0 * rng.unit());
        t += 5.0 + 40.0 * rng.unit();
    }
    y += "faults:\n";
    let mut t = 5.0 + 20.0 * rng.unit();
    let mut order = KINDS;
    let mut n = 0;
    while t < duration_s - 10.0 {
        if n % KINDS.len() == 0 {
            // Fisher-Yates.
            for i in (1..order.len()).rev() {
                order.swap(i, rng.below(i + 1));
            }
        }
        let kind = order[n % KINDS.len()];
        let len = 0.3 + 6.0 * rng.unit();
        let value = if kind == "setpoint_invalid" {
            let v = BAD_SETPOINTS_KMH[rng.below(BAD_SETPOINTS_KMH.len())];
            format!(", value_kmh: {v}")
        } else {
            String::new()
        };
        y += &format!(
            "  - {{kind: {kind}, from_s: {t:.2}, to_s: {:.2}{value}}}\n",
            t + len
        );
        t += len + 2.0 + 30.0 * rng.unit();
        n += 1;
    }
    if n == 0 {
        y += "  []\n";
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FaultKind, Scenario};

    #[test]
    fn the_soak_scenario_parses_is_seeded_and_cycles_through_every_kind() {
        let text = random_scenario(7, 120.0);
        assert_eq!(text, random_scenario(7, 120.0), "same seed, same scenario");
        assert_ne!(text, random_scenario(8, 120.0));
        let scn = Scenario::parse(&text, "soak.yaml").expect("parses");
        assert_eq!(scn.duration_s, 120.0);
        assert!(scn.faults.len() >= 4, "{} windows", scn.faults.len());
        for k in FaultKind::ALL {
            assert!(
                scn.faults[..4].iter().any(|w| w.kind == k),
                "the first four windows hold {}",
                k.name()
            );
        }
        for w in &scn.faults {
            assert!(w.to_s > w.from_s && w.to_s - w.from_s <= 6.3 + 1e-9);
            assert!(w.from_s >= 5.0 && w.to_s <= 110.0 + 6.3);
        }
        assert!(scn.terrain.length_m() >= 120.0 * 7.0);
        let short = Scenario::parse(&random_scenario(1, 8.0), "short.yaml").expect("parses");
        assert!(short.faults.is_empty());
    }
}
