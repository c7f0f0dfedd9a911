//! The loading cycle (docs/control.md, "The loading cycle"): the V-cycle as
//! a scenario form, the pile's resistance, and the metrics of each cycle.

use crate::util::{config, run_with, scenario};
use wl_sim::metrics::summarize;
use wl_sim::Mode;

#[test]
fn the_loading_cycle_reports_each_cycle_and_its_phases() {
    let c = config();
    let scn = scenario("loading_cycle");
    let cycle = scn.cycle.clone().expect("a cycle scenario");
    for mode in [Mode::FeedbackFf, Mode::Predictive] {
        let t = run_with(&scn, &c, mode);
        let s = summarize(&scn, &t, mode.name(), "elaborated");
        assert_eq!(s.cycles.len(), cycle.count, "{mode:?}");
        for k in &s.cycles {
            eprintln!(
                "{mode:?} cycle {}: {:.1} s, {:.1} m ({:+.2} m net), {:.2} g fuel, {:.1} kJ, peak {:.0} bar, relief {:.2} s",
                k.index, k.time_s, k.distance_m, k.net_distance_m, k.fuel_g, k.engine_energy_kj, k.peak_dp_bar, k.relief_open_s
            );
            assert!((k.time_s - cycle.period_s()).abs() < 1e-9);
            assert!(k.distance_m > 30.0, "{mode:?}: drove {} m", k.distance_m);
            assert!(
                k.fuel_g > 5.0 && k.fuel_g < 60.0,
                "{mode:?}: {} g",
                k.fuel_g
            );
            assert!(k.engine_energy_kj > 0.0);
            // Pushing into the pile runs the drive near its pressure cut-off.
            assert!(
                k.peak_dp_bar > 250.0,
                "{mode:?}: peak {} bar",
                k.peak_dp_bar
            );
            assert_eq!(k.phases.len(), cycle.phases.len());
            for p in &k.phases {
                assert!(
                    p.max_abs_tracking_error_kmh < 2.0,
                    "{mode:?} {}: {} km/h",
                    p.name,
                    p.max_abs_tracking_error_kmh
                );
            }
        }
        // The whole run's fuel is the cycles' and the standstill after them.
        let cycles_fuel: f64 = s.cycles.iter().map(|k| k.fuel_g).sum();
        assert!(cycles_fuel <= s.fuel_g + 1e-9 && cycles_fuel > 0.9 * s.fuel_g);
        // Every cycle after the first starts where the one before ended, as
        // the machine (a steady cycle): the same metrics.
        let (a, b) = (&s.cycles[1], &s.cycles[2]);
        assert!((a.fuel_g - b.fuel_g).abs() < 0.05 * a.fuel_g);
    }
}

#[test]
fn the_pile_resists_only_in_the_penetration_and_builds_as_the_bucket_fills() {
    let c = config();
    let scn = scenario("loading_cycle");
    let cycle = scn.cycle.clone().expect("a cycle scenario");
    let (j, pile) = cycle
        .phases
        .iter()
        .enumerate()
        .find_map(|(j, p)| p.pile.map(|pl| (j, pl)))
        .expect("a pile phase");
    let t = run_with(&scn, &c, Mode::FeedbackFf);
    let (from, to) = (cycle.phase_start_s(1, j), cycle.phase_start_s(1, j + 1));
    let mut last = 0.0;
    for s in &t.samples {
        let r = s.input.resistance_n;
        let inside = s.state.t_s > from + 0.002 && s.state.t_s < to - 0.002;
        if !(s.state.t_s > from - 0.002 && s.state.t_s < to + 0.002) {
            if cycle.at(s.state.t_s).is_none_or(|(_, p)| p != j) {
                assert_eq!(
                    r, 0.0,
                    "resistance {r} N at {} s, out of the pile",
                    s.state.t_s
                );
            }
        } else if inside {
            assert!(r >= last - 1e-9, "the pile gave way at {} s", s.state.t_s);
            assert!(r <= pile.force_n);
            last = r;
        }
    }
    assert!(
        last > 0.9 * pile.force_n,
        "the bucket filled to {last} N of {}",
        pile.force_n
    );
}
