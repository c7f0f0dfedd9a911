//! Look-ahead control (beyond the thesis, its 5.3 proposal): from the
//! terrain ahead and the path position, act before a grade arrives.
//!
//! - The engine is raised *in time*: every point of the horizon asks for
//!   the lowest engine speed at which the steady-state model holds the
//!   reference there within the optimiser's stroke cap and torque reserve;
//!   a point's demand is commanded once it is closer than the governor
//!   needs to get there (rate limit, lag and a margin). This is the 2-3 s
//!   spin-up the thesis names as the cause of the ramp-entry dip.
//! - The stroke feed-forward uses the pitch a short lead ahead (the swash
//!   plate and the line pressure need that long), not the pitch under the
//!   machine.
//!
//! The map is trusted only for *changes*: a previewed pitch is the
//! measured pitch plus the map's change between here and there, kept
//! between the measurement and the map's own value. A map whose slope is
//! off therefore adds nothing on the grade, and a displaced map cannot
//! double the measured grade.

use crate::inverse::SteadyInverse;
use serde::{Deserialize, Serialize};

/// Look-ahead settings (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PreviewParams {
    /// How far ahead (in time at the reference speed) the engine plan looks.
    pub horizon_s: f64,
    /// Spacing of the plan's points along the horizon.
    pub sample_s: f64,
    /// How far ahead the stroke feed-forward reads the pitch.
    pub stroke_lead_s: f64,
    /// Extra time the engine is given beyond its rate limit and lag.
    pub engine_margin_s: f64,
    /// Surface friction the slip estimate assumes.
    pub nominal_friction: f64,
}

/// The limits the engine plan keeps (the optimiser's, so both agree).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanLimits {
    /// Largest open-loop stroke (the rest is the feedback's authority).
    pub stroke_max: f64,
    /// Fraction of the full-load torque the pump may draw.
    pub power_reserve: f64,
}

/// The controller's map of the route: elevation against path position,
/// linear between points, level before the first and after the last.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ElevationProfile {
    s_m: Vec<f64>,
    z_m: Vec<f64>,
}

impl ElevationProfile {
    /// A profile from (path position, elevation) points; `None` unless
    /// there are two or more finite points with increasing positions.
    pub fn new(points: &[(f64, f64)]) -> Option<Self> {
        if points.len() < 2
            || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite()))
            || points.windows(2).any(|w| w[1].0 <= w[0].0)
        {
            return None;
        }
        Some(Self {
            s_m: points.iter().map(|p| p.0).collect(),
            z_m: points.iter().map(|p| p.1).collect(),
        })
    }

    /// First and last path position the profile describes.
    pub fn span_m(&self) -> (f64, f64) {
        (self.s_m[0], self.s_m[self.s_m.len() - 1])
    }

    /// Elevation at `s_m`.
    pub fn elevation_m(&self, s_m: f64) -> f64 {
        let n = self.s_m.len();
        if s_m <= self.s_m[0] {
            return self.z_m[0];
        }
        if s_m >= self.s_m[n - 1] {
            return self.z_m[n - 1];
        }
        let i = self.s_m.partition_point(|&x| x <= s_m).max(1) - 1;
        let w = (s_m - self.s_m[i]) / (self.s_m[i + 1] - self.s_m[i]);
        self.z_m[i] + w * (self.z_m[i + 1] - self.z_m[i])
    }

    /// Pitch of a machine at `s_m` with axles `ahead_m` in front and
    /// `behind_m` behind: the chord over the wheelbase, as the plant's.
    pub fn pitch_rad(&self, s_m: f64, ahead_m: f64, behind_m: f64) -> f64 {
        let rise = self.elevation_m(s_m + ahead_m) - self.elevation_m(s_m - behind_m);
        (rise / (ahead_m + behind_m)).clamp(-1.0, 1.0).asin()
    }
}

/// What the look-ahead asks for at one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LookAhead {
    /// Pitch the stroke feed-forward should use.
    pub ff_pitch_rad: f64,
    /// Engine speed the coming load needs now (0 when nothing is due).
    pub engine_speed_rad_s: f64,
    /// Steepest previewed climb over the horizon, in the direction of travel.
    pub peak_pitch_rad: f64,
    /// Steady load pressure at the feed-forward's pitch.
    pub ff_pressure_pa: f64,
    /// Rate at which that pressure is about to change: the lines' oil must
    /// be compressed by it, a flow the steady inverse does not ask for.
    pub ff_pressure_rate_pa_s: f64,
}

/// Where the machine is and what it measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewInput {
    /// Path position.
    pub distance_m: f64,
    /// Speed the controller aims at (its shaped reference).
    pub speed_mps: f64,
    /// Measured pitch.
    pub pitch_rad: f64,
    /// Measured engine speed.
    pub engine_speed_rad_s: f64,
}

/// The map's pitch at `ahead` applied as a change to the measurement
/// (see the module notes).
fn corrected(measured: f64, map_here: f64, map_there: f64) -> f64 {
    let (lo, hi) = if map_there < measured {
        (map_there, measured)
    } else {
        (measured, map_there)
    };
    (measured + map_there - map_here).clamp(lo, hi)
}

/// One look-ahead tick.
pub fn plan(
    p: &PreviewParams,
    limits: &PlanLimits,
    inv: &SteadyInverse,
    map: &ElevationProfile,
    u: &PreviewInput,
) -> LookAhead {
    let plant = inv.plant();
    let (ahead, behind) = (
        plant.vehicle.cog_to_front_axle_m,
        plant.vehicle.cog_to_rear_axle_m,
    );
    let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
    let (s, v, measured) = (
        finite(u.distance_m),
        // Signed: backwards the look-ahead reads the map behind the machine.
        finite(u.speed_mps),
        finite(u.pitch_rad),
    );
    let here = map.pitch_rad(s, ahead, behind);
    let at = |t: f64| corrected(measured, here, map.pitch_rad(s + v * t, ahead, behind));
    let lead = p.stroke_lead_s.max(0.0);
    let ff_pitch_rad = at(lead);
    let h = p.sample_s.max(1e-3);
    let ff_pressure_pa = inv.load_pressure_pa(v, ff_pitch_rad);
    let ff_pressure_rate_pa_s = (inv.load_pressure_pa(v, at(lead + h)) - ff_pressure_pa) / h;
    let e = &plant.engine;
    let w_now = if u.engine_speed_rad_s.is_finite() {
        u.engine_speed_rad_s
    } else {
        e.speed_min_rad_s
    };
    let n = if p.sample_s > 0.0 {
        (p.horizon_s / p.sample_s).ceil().clamp(0.0, 1000.0) as usize
    } else {
        0
    };
    let (mut w_cmd, mut peak) = (0.0f64, measured);
    // Most points of a horizon share a grade: solve each grade once.
    let mut solved: Vec<(f64, f64)> = Vec::new();
    // The climb that matters is the one in the direction of travel.
    let dir = if v < 0.0 { -1.0 } else { 1.0 };
    if v != 0.0 {
        for k in 0..=n {
            let t = k as f64 * p.sample_s;
            let pitch = at(t);
            peak = dir * (dir * peak).max(dir * pitch);
            let w = match solved.iter().find(|x| x.0 == pitch) {
                Some(x) => x.1,
                None => {
                    let w = inv.engine_speed_for(v, pitch, limits.stroke_max, limits.power_reserve);
                    solved.push((pitch, w));
                    w
                }
            };
            // Due once the governor needs at least the time left to get there.
            let spin_up = (w - w_now).max(0.0) / e.rate_limit_rad_s2 + e.governor_lag_s;
            if t <= spin_up + p.engine_margin_s {
                w_cmd = w_cmd.max(w);
            }
        }
    }
    LookAhead {
        ff_pitch_rad,
        engine_speed_rad_s: w_cmd,
        peak_pitch_rad: peak,
        ff_pressure_pa,
        ff_pressure_rate_pa_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_profile_interpolates_and_holds_its_ends() {
        let m = ElevationProfile::new(&[(0.0, 0.0), (10.0, 0.0), (20.0, 2.0)]).unwrap();
        assert_eq!(m.elevation_m(-5.0), 0.0);
        assert!((m.elevation_m(15.0) - 1.0).abs() < 1e-12);
        assert_eq!(m.elevation_m(30.0), 2.0);
        assert!((m.pitch_rad(15.0, 1.0, 1.0) - 0.2f64.asin()).abs() < 1e-12);
        assert_eq!(m.span_m(), (0.0, 20.0));
        assert!(ElevationProfile::new(&[(0.0, 0.0), (0.0, 1.0)]).is_none());
        assert!(ElevationProfile::new(&[(0.0, 0.0)]).is_none());
    }

    #[test]
    fn a_previewed_change_is_applied_to_the_measurement_within_bounds() {
        // Map right: the map's value ahead.
        assert!((corrected(0.0, 0.0, 0.17) - 0.17).abs() < 1e-12);
        // Map 2° too steep on the grade: the measurement.
        assert!((corrected(0.17, 0.21, 0.21) - 0.17).abs() < 1e-12);
        // Map late: the machine already climbs, the map sees the grade only ahead.
        assert!((corrected(0.17, 0.0, 0.17) - 0.17).abs() < 1e-12);
        // The grade ends ahead.
        assert!(corrected(0.17, 0.17, 0.0).abs() < 1e-12);
    }
}
