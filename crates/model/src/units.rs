//! Unit conversions used at the edges (YAML, CLI, plots). The core is SI.

use std::f64::consts::PI;

/// Pascals in one bar.
pub const PA_PER_BAR: f64 = 1.0e5;
/// Standard gravity, m/s².
pub const GRAVITY_M_S2: f64 = 9.80665;

/// bar → Pa.
pub fn bar_to_pa(bar: f64) -> f64 {
    bar * PA_PER_BAR
}
/// Pa → bar.
pub fn pa_to_bar(pa: f64) -> f64 {
    pa / PA_PER_BAR
}
/// rev/min → rad/s.
pub fn rpm_to_rad_s(rpm: f64) -> f64 {
    rpm * 2.0 * PI / 60.0
}
/// rad/s → rev/min.
pub fn rad_s_to_rpm(rad_s: f64) -> f64 {
    rad_s * 60.0 / (2.0 * PI)
}
/// km/h → m/s.
pub fn kmh_to_mps(kmh: f64) -> f64 {
    kmh / 3.6
}
/// m/s → km/h.
pub fn mps_to_kmh(mps: f64) -> f64 {
    mps * 3.6
}
/// Degrees → radians.
pub fn deg_to_rad(deg: f64) -> f64 {
    deg * PI / 180.0
}
/// Radians → degrees.
pub fn rad_to_deg(rad: f64) -> f64 {
    rad * 180.0 / PI
}
/// cm³/rev (catalogue displacement) → m³/rad (what flow = D·ω needs).
pub fn cc_per_rev_to_m3_per_rad(cc: f64) -> f64 {
    cc * 1.0e-6 / (2.0 * PI)
}
/// m³/rad → cm³/rev.
pub fn m3_per_rad_to_cc_per_rev(d: f64) -> f64 {
    d * 2.0 * PI * 1.0e6
}
/// L/min → m³/s.
pub fn lpm_to_m3_s(lpm: f64) -> f64 {
    lpm / 60_000.0
}
/// m³/s → L/min.
pub fn m3_s_to_lpm(q: f64) -> f64 {
    q * 60_000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_round_trip_and_known_values() {
        // 1000 rpm = 104.7198 rad/s
        assert!((rpm_to_rad_s(1000.0) - 104.719_755).abs() < 1e-5);
        assert!((rad_s_to_rpm(rpm_to_rad_s(1234.5)) - 1234.5).abs() < 1e-9);
        // 36 km/h = 10 m/s
        assert!((kmh_to_mps(36.0) - 10.0).abs() < 1e-12);
        assert!((pa_to_bar(bar_to_pa(350.0)) - 350.0).abs() < 1e-9);
        // 90 cm³/rev = 1.4324e-5 m³/rad
        assert!((cc_per_rev_to_m3_per_rad(90.0) - 1.432_394_5e-5).abs() < 1e-12);
        assert!((m3_s_to_lpm(lpm_to_m3_s(60.0)) - 60.0).abs() < 1e-12);
        assert!((rad_to_deg(deg_to_rad(10.0)) - 10.0).abs() < 1e-12);
        assert!((m3_per_rad_to_cc_per_rev(cc_per_rev_to_m3_per_rad(470.0)) - 470.0).abs() < 1e-9);
    }
}
