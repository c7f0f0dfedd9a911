//! Engine braking: above the start speed the reference's deceleration is
//! cut, to zero at the hold speed, so the pump cannot drive the engine past
//! its limit.

use super::GuardParams;

/// Fraction (0..=1) of the reference's deceleration limit allowed at engine
/// speed `engine_speed_rad_s`: 1 below the start speed, 0 at the hold speed.
pub fn overspeed_decel_scale(p: &GuardParams, engine_speed_rad_s: f64) -> f64 {
    let span = p.overspeed_hold_rad_s - p.overspeed_start_rad_s;
    if !engine_speed_rad_s.is_finite() || engine_speed_rad_s <= p.overspeed_start_rad_s {
        1.0
    } else if span <= 0.0 {
        0.0
    } else {
        ((p.overspeed_hold_rad_s - engine_speed_rad_s) / span).clamp(0.0, 1.0)
    }
}
