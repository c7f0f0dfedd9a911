//! The terrain-pitch IMU: the pitch of the terrain under the machine as an
//! inclinometer would report it, with white noise, a constant bias and a
//! transport delay. Pure: the noise comes from a seeded generator held in
//! the state, so a run with the same seed gives the same readings.
//!
//! The `terrain_pitch` node feeds it the machine's path speed from `/odom`;
//! [`ImuSim::observe`] integrates it to the path position (trapezoidal rule)
//! and looks the pitch up on the terrain with the same chord-over-the-axles
//! rule the plant uses ([`crate::Terrain::machine_pitch`]).
//!
//! ```
//! use wl_model::sensor::ImuParams;
//! use wl_sim::imu::ImuSim;
//! use wl_sim::Terrain;
//! let terrain = Terrain::new(&[("ramp".into(), 100.0, 0.1)]);
//! let p = ImuParams { noise_std_rad: 0.0, bias_rad: 0.0, delay_s: 0.0, seed: 1 };
//! let mut imu = ImuSim::new(p, terrain, 1.0, 1.0);
//! imu.observe(0.0, 2.0);
//! let r = imu.observe(10.0, 2.0); // 20 m up the ramp
//! assert!((r.distance_m - 20.0).abs() < 1e-12);
//! assert!((r.measured_pitch_rad - 0.1).abs() < 1e-12);
//! ```

use crate::rng::SplitMix64;
use crate::terrain::Terrain;
use std::collections::VecDeque;
use wl_model::sensor::ImuParams;

/// One reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// Time of the reading.
    pub t_s: f64,
    /// Path position the sensor believes the machine is at.
    pub distance_m: f64,
    /// The true pitch now.
    pub true_pitch_rad: f64,
    /// What the sensor reports: the pitch `delay_s` ago, plus bias and noise.
    pub measured_pitch_rad: f64,
}

/// Path position from odometry speed samples (trapezoidal): what the IMU
/// and the look-ahead of the node set both locate the machine by.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Odometer {
    last: Option<(f64, f64)>,
    distance_m: f64,
}

impl Odometer {
    /// A speed sample at `t_s` (path speed, m/s): advances the position. A
    /// sample older than the last one is ignored (the position does not go back).
    pub fn observe(&mut self, t_s: f64, speed_mps: f64) -> f64 {
        if let Some((t0, v0)) = self.last {
            if t_s > t0 {
                self.distance_m += 0.5 * (v0 + speed_mps) * (t_s - t0);
            }
        }
        if self.last.is_none_or(|(t0, _)| t_s >= t0) {
            self.last = Some((t_s, speed_mps));
        }
        self.distance_m
    }

    /// Path position reached so far.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// Whether any sample arrived.
    pub fn started(&self) -> bool {
        self.last.is_some()
    }
}

/// The IMU's state: path position, the pitch history for the delay and the
/// noise generator.
#[derive(Debug, Clone)]
pub struct ImuSim {
    params: ImuParams,
    terrain: Terrain,
    ahead_m: f64,
    behind_m: f64,
    odometer: Odometer,
    history: VecDeque<(f64, f64)>,
    rng: SplitMix64,
}

impl ImuSim {
    /// A sensor on a machine whose axles are `ahead_m` in front of and
    /// `behind_m` behind its reference point, at path position 0.
    pub fn new(params: ImuParams, terrain: Terrain, ahead_m: f64, behind_m: f64) -> Self {
        Self {
            rng: SplitMix64::new(params.seed),
            params,
            terrain,
            ahead_m,
            behind_m,
            odometer: Odometer::default(),
            history: VecDeque::new(),
        }
    }

    /// A new error model from the next reading on (the noise generator and
    /// the pitch history carry over).
    pub fn set_params(&mut self, params: ImuParams) {
        self.params = params;
    }

    /// The terrain the sensor sits on.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// Path position reached so far.
    pub fn distance_m(&self) -> f64 {
        self.odometer.distance_m()
    }

    /// A speed sample at `t_s` (path speed, m/s): advances the position and
    /// returns the reading for `t_s`. A sample older than the last one only
    /// reads (the position does not go back).
    pub fn observe(&mut self, t_s: f64, speed_mps: f64) -> Reading {
        let distance_m = self.odometer.observe(t_s, speed_mps);
        let truth = self
            .terrain
            .machine_pitch(distance_m, self.ahead_m, self.behind_m);
        self.history.push_back((t_s, truth));
        // The reading reports the latest pitch at least `delay_s` old; keep
        // just enough history for that.
        let due = t_s - self.params.delay_s;
        while self.history.len() > 1 && self.history[1].0 <= due + 1e-9 {
            self.history.pop_front();
        }
        let delayed = self.history.front().map_or(truth, |h| h.1);
        let noise = if self.params.noise_std_rad > 0.0 {
            self.params.noise_std_rad * self.rng.normal()
        } else {
            0.0
        };
        Reading {
            t_s,
            distance_m,
            true_pitch_rad: truth,
            measured_pitch_rad: delayed + self.params.bias_rad + noise,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Terrain {
        Terrain::new(&[("flat".into(), 10.0, 0.0), ("ramp".into(), 100.0, 0.2)])
    }

    fn params() -> ImuParams {
        ImuParams {
            noise_std_rad: 0.0,
            bias_rad: 0.0,
            delay_s: 0.0,
            seed: 7,
        }
    }

    #[test]
    fn bias_and_noise_have_the_stated_size() {
        let p = ImuParams {
            noise_std_rad: 0.01,
            bias_rad: 0.05,
            ..params()
        };
        let mut imu = ImuSim::new(p, Terrain::flat(), 1.0, 1.0);
        let r: Vec<f64> = (0..10_000)
            .map(|i| imu.observe(i as f64 * 0.01, 0.0).measured_pitch_rad)
            .collect();
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        let sd = (r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64).sqrt();
        assert!((mean - 0.05).abs() < 0.001, "{mean}");
        assert!((sd - 0.01).abs() < 0.0005, "{sd}");
    }

    #[test]
    fn the_delay_reports_the_pitch_that_long_ago() {
        let p = ImuParams {
            delay_s: 0.5,
            ..params()
        };
        let mut delayed = ImuSim::new(p, ramp(), 1.0, 1.0);
        let mut ideal = ImuSim::new(params(), ramp(), 1.0, 1.0);
        let mut truth = Vec::new();
        for i in 0..1000 {
            let t = i as f64 * 0.01;
            let d = delayed.observe(t, 2.0);
            let r = ideal.observe(t, 2.0);
            assert_eq!(d.true_pitch_rad, r.measured_pitch_rad);
            truth.push(r.true_pitch_rad);
            if i >= 50 {
                assert_eq!(d.measured_pitch_rad, truth[i - 50], "at {t}");
            } else {
                assert_eq!(d.measured_pitch_rad, truth[0]);
            }
        }
        // 10 s at 2 m/s: 20 m, well up the ramp.
        assert!((ideal.distance_m() - 19.98).abs() < 1e-9);
        assert!((truth[999] - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_position_integrates_speed_and_never_goes_back() {
        let mut imu = ImuSim::new(params(), ramp(), 1.0, 1.0);
        imu.observe(0.0, 0.0);
        imu.observe(1.0, 2.0); // trapezoid: 1 m
        assert!((imu.distance_m() - 1.0).abs() < 1e-12);
        imu.observe(0.5, 9.0); // late sample: read only
        assert!((imu.distance_m() - 1.0).abs() < 1e-12);
        imu.observe(2.0, 2.0);
        assert!((imu.distance_m() - 3.0).abs() < 1e-12);
    }
}
