//! The terrain-pitch IMU's error model: what the parameter files set and
//! the simulated sensor (`wl_sim::imu::ImuSim`) applies. Here, below both,
//! so reading parameters needs no simulator.

/// The sensor's error model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuParams {
    /// Standard deviation of the white noise on each reading.
    pub noise_std_rad: f64,
    /// Constant offset of every reading.
    pub bias_rad: f64,
    /// Age of the pitch a reading reports.
    pub delay_s: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}
