//! The service brake's share of braking: what hydrostatic braking cannot
//! take.
//!
//! Going down a grade (or slowing down) the motors drive the pump and the
//! pump drives the engine, whose motoring drag absorbs the power. The
//! stroke sets the ratio of engine to wheel speed, so the speed controller
//! holds the machine's speed by it, and the engine turns as fast as the
//! power it must absorb asks. Its governor cannot hold it above the
//! governed range (it is at its fuel cut), so an engine driven past
//! `engine_speed_on_rad_s` is hydrostatic braking at its bound: more power
//! would overspeed it. Only then the service brake is applied, by a PI
//! controller on the engine's speed above that threshold, taking the power
//! the engine cannot; the stroke keeps the machine's speed, so the two
//! brakes hold the set speed and the engine together. Below the threshold
//! (all level driving, since the governed range ends below it) the brake is
//! released: the integral is clamped to `[0, torque_max_nm]`, so it unwinds
//! at the rate the engine falls back.

use serde::{Deserialize, Serialize};

/// Service-brake blending settings (SI), from `cruise_controller.service_brake`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BrakeParams {
    /// Engine speed above which the service brake takes the braking power
    /// the engine cannot (above the governed range, below the overspeed limit).
    pub engine_speed_on_rad_s: f64,
    /// Brake torque per rad/s of engine speed above its threshold.
    pub engine_kp_nm_s_per_rad: f64,
    /// Brake torque per rad of engine speed above its threshold, integrated.
    pub engine_ki_nm_per_rad: f64,
    /// Braking pressure (the load pressure against the direction of travel)
    /// above which the service brake takes the braking torque the circuit
    /// cannot (below the relief, which would pass the oil and let the
    /// machine run away).
    pub pressure_on_pa: f64,
    /// Brake torque per pascal of braking pressure above its threshold.
    pub pressure_kp_nm_per_pa: f64,
    /// Brake torque per pascal-second of braking pressure above its threshold.
    pub pressure_ki_nm_per_pa_s: f64,
    /// The brakes' capacity, both axles (`machine.vehicle.service_brake`).
    pub torque_max_nm: f64,
}

impl BrakeParams {
    /// A brake that is never applied (tests, and runs that show hydrostatic
    /// braking alone).
    pub fn off() -> Self {
        Self {
            engine_speed_on_rad_s: f64::INFINITY,
            engine_kp_nm_s_per_rad: 0.0,
            engine_ki_nm_per_rad: 0.0,
            pressure_on_pa: f64::INFINITY,
            pressure_kp_nm_per_pa: 0.0,
            pressure_ki_nm_per_pa_s: 0.0,
            torque_max_nm: 0.0,
        }
    }
}

/// The blend's state: the two integrals, in brake torque.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BrakeState {
    /// Integral of the engine-speed excess (N·m), within `[0, torque_max_nm]`.
    pub engine_integral_nm: f64,
    /// Integral of the braking-pressure excess (N·m), within `[0, torque_max_nm]`.
    pub pressure_integral_nm: f64,
}

/// What the blend reads at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeInput {
    /// Measured engine speed.
    pub engine_speed_rad_s: f64,
    /// Measured load pressure, A minus B.
    pub dp_pa: f64,
    /// Measured speed of the machine (its sign is the direction of travel).
    pub speed_mps: f64,
}

/// One PI channel on `excess` (positive: hydrostatic braking past its
/// bound), its integral clamped to `[0, max]`; a non-finite excess holds
/// the integral.
fn channel(kp: f64, ki: f64, integral: f64, excess: f64, dt_s: f64, max: f64) -> (f64, f64) {
    if !excess.is_finite() {
        let i = integral.clamp(0.0, max);
        return (i, i);
    }
    let i = (integral + ki * excess * dt_s).clamp(0.0, max);
    (i, (kp * excess + i).clamp(0.0, max))
}

/// One tick: the service-brake torque (all four wheels together). Two PI
/// channels, one on the engine speed above its threshold and one on the
/// braking pressure above its threshold, add up (within the capacity).
pub fn step(p: &BrakeParams, s: &BrakeState, u: &BrakeInput, dt_s: f64) -> (BrakeState, f64) {
    let max = p.torque_max_nm.max(0.0);
    let (ei, et) = channel(
        p.engine_kp_nm_s_per_rad,
        p.engine_ki_nm_per_rad,
        s.engine_integral_nm,
        u.engine_speed_rad_s - p.engine_speed_on_rad_s,
        dt_s,
        max,
    );
    // Pressure against the direction of travel brakes; standing still
    // (or a speed that cannot be read) nothing does.
    let direction = if u.speed_mps.is_finite() {
        u.speed_mps.signum() * f64::from(u8::from(u.speed_mps != 0.0))
    } else {
        0.0
    };
    let braking_pa = -direction * u.dp_pa;
    let (pi, pt) = channel(
        p.pressure_kp_nm_per_pa,
        p.pressure_ki_nm_per_pa_s,
        s.pressure_integral_nm,
        braking_pa - p.pressure_on_pa,
        dt_s,
        max,
    );
    let state = BrakeState {
        engine_integral_nm: ei,
        pressure_integral_nm: pi,
    };
    (state, (et + pt).min(max))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> BrakeParams {
        BrakeParams {
            engine_speed_on_rad_s: 250.0,
            engine_kp_nm_s_per_rad: 400.0,
            engine_ki_nm_per_rad: 800.0,
            pressure_on_pa: 300e5,
            pressure_kp_nm_per_pa: 50.0 / 1e5,
            pressure_ki_nm_per_pa_s: 200.0 / 1e5,
            torque_max_nm: 12_000.0,
        }
    }

    fn input(engine_speed_rad_s: f64, dp_pa: f64, speed_mps: f64) -> BrakeInput {
        BrakeInput {
            engine_speed_rad_s,
            dp_pa,
            speed_mps,
        }
    }

    #[test]
    fn within_both_bounds_the_brake_stays_released() {
        let p = params();
        let mut s = BrakeState::default();
        for (w, dp, v) in [
            (0.0, 0.0, 0.0),
            (249.9, -299e5, 3.0),
            (250.0, 340e5, 3.0),
            (200.0, -340e5, -3.0),
            (200.0, -340e5, 0.0),
        ] {
            let (n, t) = step(&p, &s, &input(w, dp, v), 0.01);
            assert_eq!(t, 0.0, "engine {w} rad/s, dp {dp} Pa, speed {v} m/s");
            assert_eq!(n, BrakeState::default());
            s = n;
        }
    }

    #[test]
    fn past_the_engine_bound_the_brake_builds_up_and_unwinds_when_the_engine_falls_back() {
        let p = params();
        let mut s = BrakeState::default();
        let mut last = 0.0;
        for _ in 0..100 {
            let (n, t) = step(&p, &s, &input(260.0, -100e5, 3.0), 0.01);
            assert!(
                t > last,
                "rises while the engine stays above: {t} after {last}"
            );
            last = t;
            s = n;
        }
        // 10 rad/s over for 1 s: 4000 N·m proportional, 8000 N·m integral.
        assert!(
            (last - 12_000.0).abs() < 1e-9,
            "capped at the capacity: {last}"
        );
        assert!((s.engine_integral_nm - 8_000.0).abs() < 1e-6);
        // Back below the threshold: the proportional part goes at once, the
        // integral unwinds at the rate of the error, never below zero.
        let (n, t) = step(&p, &s, &input(245.0, -100e5, 3.0), 0.01);
        assert!((n.engine_integral_nm - 7_960.0).abs() < 1e-6);
        assert!((t - 5_960.0).abs() < 1e-6, "{t}");
        let mut s = n;
        for _ in 0..1000 {
            s = step(&p, &s, &input(200.0, -100e5, 3.0), 0.01).0;
        }
        assert_eq!(s, BrakeState::default());
    }

    #[test]
    fn past_the_pressure_bound_the_brake_acts_in_either_direction_of_travel() {
        let p = params();
        for v in [3.0, -3.0] {
            // 20 bar past the threshold against the travel: 1000 N·m at once
            // and 40 N·m integrated over the tick.
            let (s, t) = step(
                &p,
                &BrakeState::default(),
                &input(150.0, -v / 3.0 * 320e5, v),
                0.01,
            );
            assert!((t - 1040.0).abs() < 1e-6, "speed {v}: {t}");
            assert!((s.pressure_integral_nm - 40.0).abs() < 1e-9);
        }
    }

    #[test]
    fn a_broken_reading_holds_the_integrals() {
        let p = params();
        let s = BrakeState {
            engine_integral_nm: 3_000.0,
            pressure_integral_nm: 500.0,
        };
        assert_eq!(
            step(&p, &s, &input(f64::NAN, f64::NAN, 3.0), 0.01),
            (s, 3_500.0)
        );
        let off = step(&BrakeParams::off(), &s, &input(300.0, -400e5, 3.0), 0.01);
        assert_eq!(off.1, 0.0);
    }
}
