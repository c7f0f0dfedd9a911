//! One controller tick: feed-forward, the stroke's allowed directions,
//! the PID with bumpless transfer and anti-windup.

use super::{
    advance_reference_guarded, region_for, AntiWindup, CruiseInput, CruiseOutput, CruiseParams,
    CruiseState, FeedForward,
};
use crate::inverse::SteadyInverse;

/// One controller tick of length `dt_s`.
pub fn step(
    p: &CruiseParams,
    inv: &SteadyInverse,
    x: &CruiseState,
    u: &CruiseInput,
    dt_s: f64,
) -> (CruiseState, CruiseOutput) {
    let mut n = x.clone();
    let speed = u.motor_speed_rad_s * p.wheel_radius_m;
    let shaped = advance_reference_guarded(p, x, u.setpoint_mps, speed, u.engine_speed_rad_s, dt_s);
    n.reference_mps = shaped.reference_mps;
    n.reference_accel_mps2 = shaped.reference_accel_mps2;
    if !x.started {
        n.last_speed_mps = speed;
        n.started = true;
    }
    let pitch = if u.pitch_rad.is_finite() {
        u.pitch_rad
    } else {
        0.0
    };

    // Feed-forward.
    let region_now = region_for(p, x.region, u.motor_speed_rad_s);
    let ff = if let (true, Some(s)) = (u.feed_forward, u.feed_forward_stroke) {
        if s.is_finite() {
            s
        } else {
            0.0
        }
    } else if u.feed_forward {
        match p.feed_forward {
            FeedForward::RegionConstants => p
                .regions
                .get(region_now)
                .map_or(0.0, |r| r.ff_per_rad * pitch),
            FeedForward::ModelInverse => {
                inv.pitch_stroke(n.reference_mps, u.engine_speed_rad_s, pitch)
            }
        }
    } else {
        0.0
    } * u.ff_weight.clamp(0.0, 1.0);

    // The stroke may point the ways the operator (setpoint) or the shaped
    // reference wants to go, or, when both are at standstill, the way the
    // machine last went: forwards that is [0, max] as with a forward-only
    // pump, so stopping does not creep backwards; in a shuttle both ways
    // are open until the reference has crossed zero, so nothing jumps.
    let sign = |v: f64| {
        if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        }
    };
    let (want_sp, want_ref) = (sign(u.setpoint_mps), sign(n.reference_mps));
    let last = if x.direction < 0.0 { -1.0 } else { 1.0 };
    let idle = want_sp == 0.0 && want_ref == 0.0;
    let fwd = want_sp > 0.0 || want_ref > 0.0 || (idle && last > 0.0);
    let back = want_sp < 0.0 || want_ref < 0.0 || (idle && last < 0.0);
    let lo = if back {
        p.stroke_min
    } else {
        p.stroke_min.max(0.0)
    };
    let hi = if fwd {
        p.stroke_max
    } else {
        p.stroke_max.min(0.0)
    };
    n.direction = if want_ref != 0.0 { want_ref } else { last };
    let mut out = CruiseOutput {
        reference_mps: n.reference_mps,
        speed_mps: speed,
        ff,
        region: region_now,
        ..Default::default()
    };
    if !u.feedback {
        let total = u.open_loop_stroke + ff;
        out.stroke = total.max(lo).min(hi);
        out.saturated = out.stroke != total;
        n.region = region_now;
        n.last_speed_mps = speed;
        return (n, out);
    }

    let g = p.gains(region_now);
    let e = n.reference_mps - speed;
    let prop = g.kp_per_mps * e;
    // Derivative on the error, as the thesis's C(s) acts (its closed-loop
    // zeros are C's), backward Euler. The reference is shaped (its
    // acceleration and jerk limited), so it cannot kick D; acting on the
    // measurement alone would hold every commanded acceleration back by
    // Kd times it (with Table 4's Kd on km/h over five times the feedback
    // authority at 1 m/s²). A (re)started reference moves nothing in D.
    let reference_step = if x.started {
        n.reference_mps - x.reference_mps
    } else {
        0.0
    };
    let d = if g.tf_s + dt_s > 0.0 {
        (g.tf_s * x.derivative + g.kd_s2_per_m * (reference_step - (speed - n.last_speed_mps)))
            / (g.tf_s + dt_s)
    } else {
        0.0
    };
    let a = p.feedback_authority;
    let mut integral = x.integral;
    let mut transfer_excess = if p.tracking_time_s > 0.0 {
        x.transfer_excess * (-dt_s / p.tracking_time_s).exp()
    } else {
        0.0
    };
    if region_now != x.region || x.retuned {
        // Bumpless transfer: the integrator absorbs the change of P and D so
        // the feedback output is continuous across the switch (of region,
        // or of the gains themselves). Where that takes it beyond the
        // authority (Table 4's P and D, large and opposed while the machine
        // brakes or reverses), the excess is let through and fades: clamped
        // at once, the transfer was undone a tick later (a step of 0.19
        // when the operator spoke again after a deadman stop).
        integral = x.last_feedback - prop - d;
        transfer_excess = integral - integral.clamp(-a, a);
    }
    let unsat_fb = prop + integral + d;
    let fb = unsat_fb.clamp(-a, a);
    let total = u.open_loop_stroke + fb + ff;
    let stroke = total.max(lo).min(hi);
    let saturated = fb != unsat_fb || stroke != total;
    // Excess beyond every limit, in stroke units (negative when cut down).
    let excess = (fb - unsat_fb) + (stroke - total);
    let ki_dt = g.ki_per_m * dt_s;
    integral = match p.anti_windup {
        AntiWindup::None => integral + ki_dt * e,
        AntiWindup::BackCalculation => integral + ki_dt * e + dt_s / p.tracking_time_s * excess,
        AntiWindup::Conditional => {
            // Integrate unless saturated and the error pushes further into the limit.
            if saturated && excess * e < 0.0 {
                integral
            } else {
                integral + ki_dt * e
            }
        }
    };
    // With anti-windup the integrator never holds more than the feedback may give: when P
    // alone saturates, back-calculation would otherwise drive I the wrong way
    // (against the error) and leave a long tail after the saturation.
    n.integral = match p.anti_windup {
        AntiWindup::None => integral,
        _ => integral.clamp(-a + transfer_excess.min(0.0), a + transfer_excess.max(0.0)),
    };
    n.transfer_excess = transfer_excess;
    n.derivative = d;
    n.last_speed_mps = speed;
    n.region = region_now;
    n.last_feedback = fb;
    n.retuned = false;
    out.stroke = stroke;
    out.p = prop;
    out.i = n.integral;
    out.d = d;
    out.saturated = saturated;
    (n, out)
}
