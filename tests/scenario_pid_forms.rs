//! The cruise controller's mechanisms in both PID forms: the thesis's
//! (parallel on km/h, the default) and the standard form on m/s. Bumpless
//! transfer, anti-windup and region hysteresis do not depend on how the
//! three gains combine; these tests hold that, on the pure core.

use crate::util::config;
use wl_control::cruise::{self, CruiseInput, CruiseParams, CruiseState};
use wl_control::{AntiWindup, PidForm, SpeedErrorUnit, SteadyInverse};
use wl_model::units::rpm_to_rad_s;

/// The shipped controller, in the thesis's form or in the standard form on
/// m/s with the gains converted so both are the same C(s).
fn forms() -> Vec<(&'static str, CruiseParams)> {
    let thesis = config().cruise.params;
    assert_eq!(thesis.pid_form, PidForm::Parallel);
    assert_eq!(thesis.error_unit, SpeedErrorUnit::Kmh);
    let mut standard = thesis.clone();
    standard.pid_form = PidForm::Standard;
    standard.error_unit = SpeedErrorUnit::Mps;
    for (i, r) in standard.regions.iter_mut().enumerate() {
        let g = thesis.gains(i);
        r.gains.kp = g.kp_per_mps;
        r.gains.ti = g.kp_per_mps / g.ki_per_m;
        r.gains.td = g.kd_s2_per_m / g.kp_per_mps;
    }
    vec![("parallel km/h", thesis), ("standard m/s", standard)]
}

fn input(speed_mps: f64, setpoint_mps: f64, p: &CruiseParams) -> CruiseInput {
    CruiseInput {
        setpoint_mps,
        motor_speed_rad_s: speed_mps / p.wheel_radius_m,
        pitch_rad: 0.0,
        engine_speed_rad_s: rpm_to_rad_s(1200.0),
        open_loop_stroke: 0.5,
        feedback: true,
        feed_forward: false,
        feed_forward_stroke: None,
        ff_weight: 1.0,
    }
}

#[test]
fn scenario_both_forms_are_one_controller_when_the_gains_are_converted() {
    let f = forms();
    let inv = SteadyInverse::new(&config().plant.plant);
    let (a, b) = (&f[0].1, &f[1].1);
    for i in 0..a.regions.len() {
        let (ga, gb) = (a.gains(i), b.gains(i));
        assert!((ga.kp_per_mps - gb.kp_per_mps).abs() < 1e-12);
        assert!((ga.ki_per_m - gb.ki_per_m).abs() < 1e-9 * ga.ki_per_m);
        assert!((ga.kd_s2_per_m - gb.kd_s2_per_m).abs() < 1e-12);
    }
    // The thesis's reading: Kp 3.6 times the m/s reading of Table 4's
    // first column, Ki = 3.6 × the "Ti" column.
    assert!((a.gains(0).kp_per_mps - 3.6 * 0.7267).abs() < 1e-12);
    assert!((a.gains(0).ki_per_m - 3.6 * 3.0538).abs() < 1e-12);
    let (mut xa, mut xb) = (CruiseState::default(), CruiseState::default());
    for k in 0..300 {
        let v = 1.0 + 0.004 * k as f64;
        let (na, oa) = cruise::step(a, &inv, &xa, &input(v, 3.0, a), 0.01);
        let (nb, ob) = cruise::step(b, &inv, &xb, &input(v, 3.0, b), 0.01);
        assert!(
            (oa.stroke - ob.stroke).abs() < 1e-9,
            "tick {k}: {oa:?} vs {ob:?}"
        );
        (xa, xb) = (na, nb);
    }
}

#[test]
fn scenario_region_switch_is_bumpless_in_both_forms() {
    let inv = SteadyInverse::new(&config().plant.plant);
    for (name, p) in forms() {
        // The reference follows the setpoint at once, so the error is a
        // constant 2 cm/s while the speed rises at 0.05 m/s² through the
        // 25 rpm edge and its 1 rpm hysteresis: without the transfer P would
        // jump (Kp differs between the regions) by 0.010 stroke. (D acts on
        // the error, which does not move; the integral is slowed tenfold so
        // the 2.4 s keep the feedback inside its authority.)
        let mut p = CruiseParams {
            reference_time_constant_s: 0.0,
            reference_max_jerk_mps3: 1e6,
            ..p
        };
        for r in &mut p.regions {
            r.gains.ti *= match p.pid_form {
                PidForm::Parallel => 0.1,
                PidForm::Standard => 10.0,
            };
        }
        let edge_mps = rpm_to_rad_s(25.0) * p.wheel_radius_m;
        let speed = |k: usize| edge_mps - 0.02 + 0.0005 * k as f64;
        // Started on the reference (else its first step kicks D).
        let mut x = CruiseState::bumpless(&p, speed(0), 0.5, 0.5);
        x.reference_mps += 0.02;
        let mut last: Option<(usize, f64)> = None;
        let mut switches = 0;
        for k in 0..240 {
            let v = speed(k);
            let (n, o) = cruise::step(&p, &inv, &x, &input(v, v + 0.02, &p), 0.01);
            assert!(
                o.stroke > 0.35 && o.stroke < 0.65,
                "{name}: saturated {o:?}"
            );
            // (The first ticks are the start: the reference takes up the error.)
            if let (Some((r, s)), true) = (last, k > 10) {
                // Across the switch the integrator takes P and D's change
                // (without the transfer, a step of 0.010).
                assert!(
                    (o.stroke - s).abs() < 4e-3,
                    "{name}: tick {k} moved {}",
                    o.stroke - s
                );
                switches += usize::from(r != o.region);
            }
            last = Some((o.region, o.stroke));
            x = n;
        }
        assert_eq!(switches, 1, "{name}");
        // A new gain set takes over without a jump too (retune).
        let mut tuned = p.clone();
        for r in &mut tuned.regions {
            r.gains.kp *= 3.0;
        }
        let (v1, v2) = (speed(240), speed(241));
        let (x1, o1) = cruise::step(&p, &inv, &x, &input(v1, v1 + 0.02, &p), 0.01);
        let x1 = CruiseState {
            retuned: true,
            ..x1
        };
        let (_, o2) = cruise::step(&tuned, &inv, &x1, &input(v2, v2 + 0.02, &p), 0.01);
        assert!((o2.stroke - o1.stroke).abs() < 2e-3, "{name}: retune jump");
        assert!((o2.p - 3.0 * o1.p).abs() < 1e-9, "{name}: the new Kp acts");
    }
}

#[test]
fn scenario_hysteresis_holds_the_region_against_noise_in_both_forms() {
    for (name, p) in forms() {
        let mut r = cruise::region_for(&p, 0, rpm_to_rad_s(24.0));
        assert_eq!(r, 0);
        for k in 0..100 {
            // ±0.5 rpm around the edge, inside the 1 rpm hysteresis.
            let n = rpm_to_rad_s(25.0 + if k % 2 == 0 { 0.5 } else { -0.5 });
            let next = cruise::region_for(&p, r, n);
            assert_eq!(next, r, "{name}: chattered at tick {k}");
            r = next;
        }
        assert_eq!(cruise::region_for(&p, r, rpm_to_rad_s(26.5)), 1, "{name}");
    }
}

#[test]
fn scenario_anti_windup_bounds_the_integrator_in_both_forms() {
    let inv = SteadyInverse::new(&config().plant.plant);
    for (name, p) in forms() {
        let run = |aw: AntiWindup| {
            let p = CruiseParams {
                anti_windup: aw,
                ..p.clone()
            };
            // 10 s at a 1 m/s error with the stroke already at its limit,
            // then the error reverses: how long until the stroke comes off it?
            let mut u = input(2.0, 3.0, &p);
            u.open_loop_stroke = 0.95;
            let mut x = CruiseState::bumpless(&p, 2.0, 0.95, 0.95);
            x.reference_mps = 3.0;
            let mut peak_i = 0.0f64;
            for _ in 0..1000 {
                let (n, o) = cruise::step(&p, &inv, &x, &u, 0.01);
                peak_i = peak_i.max(o.i);
                x = n;
            }
            let u = CruiseInput {
                setpoint_mps: 1.9,
                ..u
            };
            x.reference_mps = 1.9;
            let mut ticks = 0;
            loop {
                let (n, o) = cruise::step(&p, &inv, &x, &u, 0.01);
                x = n;
                if o.stroke < p.stroke_max - 1e-6 || ticks > 5000 {
                    break;
                }
                ticks += 1;
            }
            (peak_i, ticks)
        };
        for aw in [AntiWindup::BackCalculation, AntiWindup::Conditional] {
            let (peak, ticks) = run(aw);
            assert!(
                peak <= p.feedback_authority + 1e-12,
                "{name} {aw:?}: I = {peak}"
            );
            assert!(ticks < 20, "{name} {aw:?}: {ticks} ticks on the limit");
        }
        let (peak, ticks) = run(AntiWindup::None);
        assert!(peak > 1.0, "{name}: without anti-windup I = {peak}");
        assert!(ticks > 50, "{name}: without anti-windup {ticks} ticks");
    }
}

#[test]
fn scenario_the_derivative_acts_on_the_error_in_both_forms() {
    let inv = SteadyInverse::new(&config().plant.plant);
    for (name, p) in forms() {
        let p = CruiseParams {
            reference_time_constant_s: 0.0,
            reference_max_jerk_mps3: 1e6,
            ..p
        };
        let kd = p.gains(0).kd_s2_per_m;
        // The speed rises at 0.5 m/s² in the low region (0.5 -> 0.7 m/s).
        let speed = |k: usize| 0.5 + 0.005 * k as f64;
        let run = |setpoint: &dyn Fn(usize) -> f64| {
            let mut x = CruiseState::bumpless(&p, speed(0), 0.5, 0.5);
            x.reference_mps = setpoint(0);
            let mut d = f64::NAN;
            for k in 1..40 {
                let (n, o) = cruise::step(&p, &inv, &x, &input(speed(k), setpoint(k), &p), 0.01);
                assert_eq!(o.region, 0, "{name}");
                (x, d) = (n, o.d);
            }
            d
        };
        // A reference the speed follows moves no D (on the measurement it
        // would hold the acceleration back by Kd × 0.5 m/s²)...
        let tracking = run(&|k| speed(k) + 0.01);
        assert!(tracking.abs() < 1e-9, "{name}: D {tracking}");
        // ...a reference that stands while the speed rises moves D by -Kd a.
        let standing = run(&|_| 0.6);
        assert!(
            (standing + kd * 0.5).abs() < 1e-3 * kd,
            "{name}: D {standing}, Kd {kd}"
        );
    }
}

/// A transfer (here a retune; a region switch is the same) that needs the
/// integrator beyond the feedback authority: the feedback was saturated at
/// −0.2 while D, large and positive (Table 4's Kd on a machine that stops
/// braking), pulls the other way. What the transfer put there stays and
/// fades over the tracking time: before, the anti-windup's clamp took it
/// out on the next tick, a step of 0.128 here (0.19 in the node set when
/// the operator spoke again after a deadman stop).
#[test]
fn scenario_a_transfer_beyond_the_authority_is_not_undone_on_the_next_tick() {
    let inv = SteadyInverse::new(&config().plant.plant);
    for (name, p) in forms() {
        assert_eq!(p.anti_windup, AntiWindup::BackCalculation);
        let a = p.feedback_authority;
        let v = 2.0;
        let x0 = CruiseState::bumpless(&p, v, 0.5, 0.5 - a);
        let mut x = CruiseState {
            derivative: 0.2,
            retuned: true,
            ..x0
        };
        let mut last = None;
        for k in 0..600 {
            let (n, o) = cruise::step(&p, &inv, &x, &input(v, v, &p), 0.01);
            if k == 0 {
                assert!(n.integral < -a - 0.1, "{name}: no excess: {n:?}");
            }
            if let Some(s) = last {
                let step: f64 = o.stroke - s;
                assert!(step.abs() < 0.01, "{name}: tick {k} stepped by {step}");
            }
            last = Some(o.stroke);
            x = n;
        }
        assert!(
            x.integral.abs() <= a + 0.01,
            "{name}: the excess did not fade: {}",
            x.integral
        );
    }
}
