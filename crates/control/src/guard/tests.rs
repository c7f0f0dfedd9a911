//! The guards' tests: setpoints and the deadman, overspeed, IMU staleness,
//! state loss and the safe stop, droop, relief.

use super::*;

fn params() -> GuardParams {
    GuardParams {
        setpoint_min_mps: 0.0,
        setpoint_max_mps: 7.0,
        deadman_timeout_s: 0.5,
        imu_timeout_s: 0.1,
        ff_fade_time_s: 1.0,
        state_timeout_s: 0.1,
        safe_stroke: 0.0,
        safe_stroke_rate_per_s: 0.25,
        safe_stroke_ease_s: 0.0,
        droop_fraction: 0.15,
        droop_backoff_per_s: 0.5,
        engine_rate_limit_rad_s2: 52.0,
        engine_lag_s: 0.0,
        relief_pressure_pa: 350e5,
        relief_margin_pa: 10e5,
        relief_warn_s: 1.0,
        overspeed_start_rad_s: 235.0,
        overspeed_hold_rad_s: 241.0,
    }
}

fn healthy(now_s: f64) -> GuardInput {
    GuardInput {
        now_s,
        imu_age_s: 0.0,
        state_fresh: true,
        engine_speed_rad_s: 150.0,
        engine_cmd_rad_s: 150.0,
        dp_pa: 100e5,
    }
}

#[test]
fn bad_setpoints_are_rejected_and_the_last_valid_one_stands() {
    let p = params();
    let mut g = SetpointGuard::default();
    assert_eq!(
        g.tick(&p, 0.0, Some(0.0)),
        0.0,
        "nothing received: standstill"
    );
    g.receive(&p, 3.0, 0.0).expect("valid");
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.1, 7.1, 1e300] {
        assert!(g.receive(&p, bad, 0.1).is_err(), "{bad} accepted");
    }
    assert_eq!(g.tick(&p, 0.2, Some(0.0)), 3.0);
    assert_eq!(g.rejected(), 6);
    assert!(g.take_faults().has(Fault::SetpointRejected));
    assert!(!g.take_faults().has(Fault::SetpointRejected), "cleared");
}

#[test]
fn before_any_setpoint_the_measured_speed_is_held_for_one_deadman_timeout() {
    let p = params();
    let mut g = SetpointGuard::default();
    // A look (a diagnostic) starts nothing.
    assert_eq!(g.tick(&p, 10.0, None), 0.0);
    // The first tick: a restarted controller on a moving machine.
    assert_eq!(g.tick(&p, 10.0, Some(2.5)), 2.5);
    assert_eq!(g.tick(&p, 10.5, Some(9.0)), 2.5, "held from the first tick");
    assert_eq!(g.tick(&p, 10.51, Some(2.5)), 0.0, "nobody spoke: stop");
    assert!(!g.deadman(), "not a trip: nothing was ever heard");
    // Outside the limits or not finite, the hold is inside them.
    let mut g = SetpointGuard::default();
    assert_eq!(g.tick(&p, 0.0, Some(8.0)), 7.0);
    let mut g = SetpointGuard::default();
    assert_eq!(g.tick(&p, 0.0, Some(f64::NAN)), 0.0);
    // Heard: the setpoint, whatever was held.
    let mut g = SetpointGuard::default();
    g.tick(&p, 0.0, Some(2.5));
    g.receive(&p, 1.0, 0.2).expect("valid");
    assert_eq!(g.tick(&p, 0.3, Some(2.5)), 1.0);
}

#[test]
fn a_setpoint_heard_before_the_clock_was_taken_counts_from_it() {
    let p = params();
    // Heard at time 0 (no state yet), the first state at 15.5 s.
    let mut g = SetpointGuard::default();
    g.receive(&p, 2.5, 0.0).expect("valid");
    g.rebase(15.5);
    assert_eq!(g.tick(&p, 15.5, Some(2.5)), 2.5, "not tripped at once");
    assert_eq!(
        g.tick(&p, 16.01, Some(2.5)),
        0.0,
        "and trips on the new clock"
    );
    // A restarted plant's clock (back from 15 s to 0): the deadman counts
    // there, not from 15 s.
    let mut g = SetpointGuard::default();
    g.receive(&p, 2.0, 15.0).expect("valid");
    g.rebase(0.2);
    assert_eq!(g.tick(&p, 0.7, Some(0.0)), 2.0);
    assert_eq!(g.tick(&p, 0.71, Some(0.0)), 0.0);
    assert!(g.deadman());
    // A tripped deadman stays tripped.
    g.rebase(1.0);
    assert_eq!(g.tick(&p, 1.0, Some(0.0)), 0.0);
}

#[test]
fn deadman_stops_and_only_a_fresh_setpoint_recovers() {
    let p = params();
    let mut g = SetpointGuard::default();
    g.receive(&p, 3.0, 0.0).expect("valid");
    assert_eq!(
        g.tick(&p, 0.5, Some(0.0)),
        3.0,
        "at the timeout: still valid"
    );
    assert_eq!(g.tick(&p, 0.51, Some(0.0)), 0.0);
    assert!(g.take_faults().has(Fault::Deadman));
    // A rejected message does not recover it.
    let _ = g.receive(&p, f64::NAN, 0.6);
    assert_eq!(g.tick(&p, 0.6, Some(0.0)), 0.0);
    g.receive(&p, 2.0, 0.7).expect("valid");
    assert_eq!(g.tick(&p, 0.7, Some(0.0)), 2.0);
    assert!(!g.take_faults().has(Fault::Deadman));
}

#[test]
fn new_limits_hold_at_once_for_new_and_standing_setpoints() {
    let mut p = params();
    let mut g = SetpointGuard::default();
    g.receive(&p, 5.0, 0.0).expect("valid");
    p.setpoint_max_mps = 3.0;
    g.retune(&p);
    assert_eq!(
        g.tick(&p, 0.1, Some(0.0)),
        3.0,
        "standing setpoint brought inside"
    );
    assert!(g.receive(&p, 4.0, 0.2).is_err(), "above the new max");
    assert_eq!(g.tick(&p, 0.3, Some(0.0)), 3.0);
    p.deadman_timeout_s = 0.1;
    assert_eq!(g.tick(&p, 0.35, Some(0.0)), 0.0, "the new timeout, at once");
}

#[test]
fn overspeed_scale_falls_from_one_to_zero() {
    let p = params();
    assert_eq!(overspeed_decel_scale(&p, 200.0), 1.0);
    assert!((overspeed_decel_scale(&p, 238.0) - 0.5).abs() < 1e-12);
    assert_eq!(overspeed_decel_scale(&p, 300.0), 0.0);
    assert_eq!(overspeed_decel_scale(&p, f64::NAN), 1.0);
}

#[test]
fn stale_imu_fades_feed_forward_out_and_back_in() {
    let p = params();
    let mut g = CruiseGuard::default();
    let mut t = 0.0;
    let mut w = Vec::new();
    for k in 0..300 {
        t = k as f64 * 0.01;
        let mut u = healthy(t);
        if (1.0..2.5).contains(&t) {
            u.imu_age_s = t - 1.0 + 0.011;
        }
        let d = g.tick(&p, &u, 0.5);
        w.push((t, d.ff_weight, d.faults.has(Fault::ImuStale)));
    }
    let at = |s: f64| {
        w.iter()
            .find(|x| x.0 >= s - 1e-9)
            .copied()
            .unwrap_or((t, 0.0, false))
    };
    assert_eq!(at(0.9).1, 1.0);
    assert!(at(1.2).2, "stale flagged after the timeout");
    assert!((at(1.6).1 - 0.5).abs() < 0.03, "half faded: {:?}", at(1.6));
    assert_eq!(at(2.4).1, 0.0);
    assert!(!at(2.6).2);
    assert!(
        at(2.9).1 > 0.3 && at(2.9).1 < 0.5,
        "fading back: {:?}",
        at(2.9)
    );
    // Never a step: at most one fade increment a tick.
    assert!(w.windows(2).all(|p| (p[1].1 - p[0].1).abs() <= 0.0101));
}

#[test]
fn lost_state_ramps_to_the_safe_stroke_and_restarts_when_back() {
    let p = params();
    let mut g = CruiseGuard::default();
    let mut stroke = 0.6;
    assert!(
        g.tick(&p, &healthy(0.0), stroke).restart,
        "first tick starts"
    );
    let mut lost_seen = false;
    for k in 1..=300 {
        let t = k as f64 * 0.01;
        let mut u = healthy(t);
        u.state_fresh = t > 2.0;
        let d = g.tick(&p, &u, stroke);
        if let Some(h) = d.hold_stroke {
            assert!((h - stroke).abs() <= 0.25 * 0.01 + 1e-12, "a jump");
            stroke = h;
            lost_seen |= d.faults.has(Fault::StateLost);
        } else {
            assert_eq!(d.restart, (t - 2.01).abs() < 1e-9, "restart at {t}");
            assert!(!d.faults.has(Fault::StateLost));
        }
    }
    assert!(lost_seen);
    assert!((stroke - (0.6 - 0.25 * 1.9)).abs() < 0.02, "{stroke}");
    // A restarted plant's states start again near 0: a new timeline,
    // the controller restarts from the stroke in force.
    assert!(!g.tick(&p, &healthy(3.01), stroke).restart);
    assert!(g.tick(&p, &healthy(0.01), stroke).restart, "new timeline");
    assert!(!g.tick(&p, &healthy(0.02), stroke).restart);
}

#[test]
fn the_safe_stop_eases_out_onto_the_safe_stroke() {
    let mut p = params();
    p.safe_stroke_ease_s = 1.6;
    let dt = 0.01;
    let (mut s, mut steps) = (0.7, Vec::new());
    for k in 1..=600 {
        let step = safe_stop_step(&p, (s - p.safe_stroke).abs(), dt);
        s -= step;
        steps.push(step);
        let t = k as f64 * dt;
        let profile = safe_stop_stroke(&p, 0.7, t);
        assert!((s - profile).abs() < 0.005, "{s} vs {profile} at {t}");
    }
    // The plain ramp until 0.2 from the end, then eased: 2.0 s + 1.6 s.
    assert!(steps.iter().all(|&d| d <= 0.25 * dt + 1e-12));
    let landed = steps.iter().rposition(|&d| d > 0.0).expect("moved") + 1;
    assert!(
        (landed as f64 * dt - 3.6).abs() < 0.05,
        "landed at {landed}"
    );
    assert_eq!(s, p.safe_stroke);
    // The rate falls to zero: the last steps are a small part of the ramp's.
    assert!(steps[landed - 5..landed]
        .iter()
        .all(|&d| d < 0.1 * 0.25 * dt));
    assert!((safe_stop_stroke(&p, 0.7, 1.0) - 0.45).abs() < 1e-12);
    assert!(
        (safe_stop_stroke(&p, -0.7, 1.0) + 0.45).abs() < 1e-12,
        "reverse"
    );
    p.safe_stroke_ease_s = 0.0;
    assert_eq!(safe_stop_stroke(&p, 0.7, 2.8), 0.0);
    assert_eq!(safe_stop_step(&p, 0.7, dt), 0.25 * dt);
}

#[test]
fn droop_backs_the_stroke_off_and_releases_it() {
    let p = params();
    let mut g = CruiseGuard::default();
    let mut caps = Vec::new();
    for k in 0..400 {
        let t = k as f64 * 0.01;
        let mut u = healthy(t);
        if (1.0..2.0).contains(&t) {
            u.engine_speed_rad_s = 110.0; // 27 % below 150
        }
        let d = g.tick(&p, &u, 0.7);
        caps.push((t, d.stroke_cap, d.faults.has(Fault::EngineDroop)));
    }
    let at = |s: f64| caps[(s * 100.0).round() as usize];
    assert!(at(0.5).1.is_infinite() && !at(0.5).2);
    assert!(at(1.5).2);
    assert!(
        (at(1.5).1 - (0.7 - 0.5 * 0.5)).abs() < 0.02,
        "{:?}",
        at(1.5)
    );
    assert!(!at(2.5).2 && at(2.5).1 < 0.7, "releasing: {:?}", at(2.5));
    assert!(at(3.9).1.is_infinite(), "released: {:?}", at(3.9));
}

#[test]
fn a_commanded_engine_speed_rise_is_not_droop() {
    let p = params();
    let mut g = CruiseGuard::default();
    let mut n: f64 = 105.0;
    for k in 0..300 {
        let mut u = healthy(k as f64 * 0.01);
        u.engine_cmd_rad_s = 230.0;
        n = (n + 52.0 * 0.01).min(230.0);
        u.engine_speed_rad_s = n;
        assert!(
            !g.tick(&p, &u, 0.5).faults.has(Fault::EngineDroop),
            "at {k}"
        );
    }
}

/// The droop flags, from the step on, of an engine steady at 1000 rpm
/// for 1 s that then follows a step of its command to 2200 rpm as the
/// plant's governor does (rate limit, then `lag_s`) and reads
/// `shortfall` below that.
fn droop_on_a_commanded_rise(p: &GuardParams, lag_s: f64, shortfall: f64) -> Vec<bool> {
    let mut g = CruiseGuard::default();
    let dt = 0.01;
    let (mut limited, mut lagged) = (105.0_f64, 105.0_f64);
    (0..500)
        .filter_map(|k| {
            let mut u = healthy(k as f64 * dt);
            let rising = k >= 100;
            u.engine_cmd_rad_s = if rising { 230.0 } else { 105.0 };
            limited += (u.engine_cmd_rad_s - limited).min(p.engine_rate_limit_rad_s2 * dt);
            lagged = limited + (lagged - limited) * (-dt / lag_s).exp();
            u.engine_speed_rad_s = lagged * if rising { 1.0 - shortfall } else { 1.0 };
            let droop = g.tick(p, &u, 0.5).faults.has(Fault::EngineDroop);
            rising.then_some(droop)
        })
        .collect()
}

#[test]
fn a_rise_through_the_governor_lag_is_not_droop_and_a_real_droop_still_is() {
    let mut p = params();
    p.droop_fraction = 0.1;
    p.engine_lag_s = 0.15;
    // The governor lag (7.8 rad/s behind the rate limit) and a load
    // droop of 5 %: within the 10 %, so no droop.
    assert!(!droop_on_a_commanded_rise(&p, 0.15, 0.05).contains(&true));
    // The same engine against an expectation without the lag: flagged.
    let mut no_lag = p.clone();
    no_lag.engine_lag_s = 0.0;
    assert!(droop_on_a_commanded_rise(&no_lag, 0.15, 0.05).contains(&true));
    // A real droop (12 % below the lagged command) still is one, all the
    // way up.
    let flags = droop_on_a_commanded_rise(&p, 0.15, 0.12);
    assert!(flags.iter().all(|&f| f), "{:?}", &flags[..10]);
}

#[test]
fn relief_open_too_long_is_flagged() {
    let p = params();
    let mut g = CruiseGuard::default();
    let mut first = None;
    for k in 0..300 {
        let t = k as f64 * 0.01;
        let mut u = healthy(t);
        if t >= 0.5 {
            u.dp_pa = 345e5;
        }
        if g.tick(&p, &u, 0.5).faults.has(Fault::ReliefOpen) && first.is_none() {
            first = Some(t);
        }
    }
    let t = first.expect("flagged");
    assert!((t - 1.51).abs() < 0.011, "flagged at {t}");
}
