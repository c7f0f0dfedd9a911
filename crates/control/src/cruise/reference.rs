//! The shaped speed reference: a first-order approach with limited
//! acceleration and jerk, the overspeed guard's cut of the deceleration,
//! and where a (re)started reference begins.

use super::{CruiseParams, CruiseState};
use crate::guard::overspeed_decel_scale;

/// The state with its reference advanced one tick toward `setpoint_mps`:
/// a first-order approach (time constant `reference_time_constant_s`) whose
/// acceleration and jerk are limited, so a step from 0 to full speed is
/// shaped, not obeyed. The optimiser uses it too, so both act on the same speed.
pub fn advance_reference(
    p: &CruiseParams,
    x: &CruiseState,
    setpoint_mps: f64,
    speed_mps: f64,
    dt_s: f64,
) -> CruiseState {
    advance_reference_guarded(p, x, setpoint_mps, speed_mps, f64::NAN, dt_s)
}

/// [`advance_reference`] with the overspeed guard: at engine speed
/// `engine_speed_rad_s` the deceleration limit is scaled by
/// [`overspeed_decel_scale`] (NaN: no guard), so the pump cannot drive the
/// engine past its limit while the machine slows down.
pub fn advance_reference_guarded(
    p: &CruiseParams,
    x: &CruiseState,
    setpoint_mps: f64,
    speed_mps: f64,
    engine_speed_rad_s: f64,
    dt_s: f64,
) -> CruiseState {
    let decel_max =
        p.reference_max_accel_mps2 * overspeed_decel_scale(&p.guard, engine_speed_rad_s);
    let accel_max = p.reference_max_accel_mps2;
    let mut n = x.clone();
    let (v, a) = if x.started {
        (x.reference_mps, x.reference_accel_mps2)
    } else {
        (start_reference(setpoint_mps, speed_mps), 0.0)
    };
    let setpoint = if setpoint_mps.is_finite() {
        setpoint_mps
    } else {
        v
    };
    let gap = setpoint - v;
    let wanted = if p.reference_time_constant_s > 0.0 {
        gap / p.reference_time_constant_s
    } else {
        gap / dt_s
    };
    // Both directions: slowing down (toward standstill) is limited by the
    // deceleration limit the overspeed guard cuts, speeding up (away from
    // it, forwards or backwards) by the acceleration limit. A direction
    // change passes through standstill under both (a shuttle).
    let (lo, hi) = if v > 0.0 {
        (-decel_max, accel_max)
    } else if v < 0.0 {
        (-accel_max, decel_max)
    } else {
        (-accel_max, accel_max)
    };
    let wanted = wanted.clamp(lo, hi);
    let jerk = p.reference_max_jerk_mps3 * dt_s;
    let mut accel = a + (wanted - a).clamp(-jerk, jerk);

    let mut next = v + accel * dt_s;
    // Never shoot past the setpoint: arrive and stop accelerating.
    if gap * (setpoint - next) < 0.0 || gap == 0.0 {
        next = setpoint;
        accel = 0.0;
    }
    n.reference_mps = next;
    n.reference_accel_mps2 = accel;
    n.started = true;
    n
}

/// A reference put back on a machine moving at `speed_mps` with
/// `accel_mps2` (a controller tracking the stroke it is given, as after a
/// state loss): it takes up the speed and the acceleration, so the error
/// and its rate are zero and the derivative, which acts on the error, sees
/// no step (at zero acceleration on a machine the safe stop still brakes at
/// about 1 m/s², Table 4's Kd turns that rate of error into 0.24 stroke in
/// a tick). Rolling against the setpoint's direction it starts at
/// standstill, at rest (as a started reference does).
pub fn restarted_reference(setpoint_mps: f64, speed_mps: f64, accel_mps2: f64) -> CruiseState {
    let reference_mps = start_reference(setpoint_mps, speed_mps);
    let moving_on = reference_mps == speed_mps && accel_mps2.is_finite();
    CruiseState {
        reference_mps,
        reference_accel_mps2: if moving_on { accel_mps2 } else { 0.0 },
        last_speed_mps: speed_mps,
        started: true,
        ..CruiseState::default()
    }
}

/// Where a (re)started reference begins: at the measured speed, unless the
/// machine rolls against the setpoint's direction (it springs back after a
/// hard hydrostatic stop, or a grade pulls it back); then at standstill, so
/// the reference never starts by pointing away from where the operator
/// wants to go.
fn start_reference(setpoint_mps: f64, speed_mps: f64) -> f64 {
    if !speed_mps.is_finite() {
        0.0
    } else if setpoint_mps > 0.0 {
        speed_mps.max(0.0)
    } else if setpoint_mps < 0.0 {
        speed_mps.min(0.0)
    } else {
        speed_mps
    }
}

/// The shaped reference after one more tick (see [`advance_reference`]).
pub fn next_reference(
    p: &CruiseParams,
    x: &CruiseState,
    setpoint_mps: f64,
    speed_mps: f64,
    dt_s: f64,
) -> f64 {
    advance_reference(p, x, setpoint_mps, speed_mps, dt_s).reference_mps
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cruise::{AntiWindup, FeedForward, PidForm, PidGains, Region, SpeedErrorUnit};
    use crate::guard::GuardParams;
    use crate::preview::PreviewParams;

    fn params() -> CruiseParams {
        let gains = PidGains {
            kp: 0.7,
            ti: 3.0,
            td: 0.3,
            tf_s: 0.04,
        };
        CruiseParams {
            regions: vec![Region {
                lo_rad_s: 0.0,
                hi_rad_s: 100.0,
                gains,
                ff_per_rad: 1.6,
            }],
            pid_form: PidForm::Standard,
            error_unit: SpeedErrorUnit::Mps,
            region_hysteresis_rad_s: 0.1,
            feedback_authority: 0.2,
            stroke_min: -1.0,
            stroke_max: 1.0,
            anti_windup: AntiWindup::BackCalculation,
            tracking_time_s: 1.0,
            reference_time_constant_s: 1.0,
            reference_max_accel_mps2: 1.0,
            reference_max_jerk_mps3: 2.0,
            feed_forward: FeedForward::RegionConstants,
            wheel_radius_m: 0.65,
            preview: PreviewParams {
                horizon_s: 3.0,
                sample_s: 0.1,
                stroke_lead_s: 0.1,
                engine_margin_s: 0.5,
                nominal_friction: 0.8,
            },
            guard: GuardParams::inactive(),
            service_brake: crate::brake::BrakeParams::off(),
        }
    }

    /// The shaped reference from `from` toward `to`, 10 ms ticks.
    fn shaped(p: &CruiseParams, from: f64, to: f64, seconds: f64) -> Vec<(f64, f64)> {
        let mut x = advance_reference(p, &CruiseState::default(), from, from, 0.01);
        let mut out = Vec::new();
        for _ in 0..(seconds / 0.01) as usize {
            x = advance_reference(p, &x, to, from, 0.01);
            out.push((x.reference_mps, x.reference_accel_mps2));
        }
        out
    }

    #[test]
    fn a_shuttle_reference_is_the_mirror_image_and_crosses_standstill_once() {
        let p = params();
        let fwd_to_back = shaped(&p, 3.0, -3.0, 12.0);
        let back_to_fwd = shaped(&p, -3.0, 3.0, 12.0);
        for (a, b) in fwd_to_back.iter().zip(&back_to_fwd) {
            assert_eq!(a.0, -b.0);
            assert!(a.1.abs() <= p.reference_max_accel_mps2);
        }
        for w in fwd_to_back.windows(2) {
            assert!((w[1].1 - w[0].1).abs() <= p.reference_max_jerk_mps3 * 0.01 + 1e-12);
        }
        let crossings = fwd_to_back
            .windows(2)
            .filter(|w| w[0].0 > 0.0 && w[1].0 <= 0.0);
        assert_eq!(crossings.count(), 1);
        let end = fwd_to_back.last().map_or(0.0, |x| x.0);
        assert!((end + 3.0).abs() < 2e-3, "arrives backwards: {end}");
    }

    #[test]
    fn the_overspeed_guard_cuts_the_deceleration_in_both_directions_only() {
        let mut p = params();
        p.guard.overspeed_start_rad_s = 230.0;
        p.guard.overspeed_hold_rad_s = 240.0;
        for dir in [1.0, -1.0] {
            let mut x = advance_reference(&p, &CruiseState::default(), 3.0 * dir, 3.0 * dir, 0.01);
            // Slowing down with the engine at the hold speed: not at all.
            for _ in 0..100 {
                x = advance_reference_guarded(&p, &x, 0.0, 3.0 * dir, 245.0, 0.01);
            }
            assert_eq!(x.reference_mps, 3.0 * dir, "held ({dir})");
            // Speeding up in the direction of travel is not engine braking.
            for _ in 0..100 {
                x = advance_reference_guarded(&p, &x, 5.0 * dir, 3.0 * dir, 245.0, 0.01);
            }
            assert!(x.reference_mps * dir > 3.5, "accelerates ({dir})");
        }
    }
}
