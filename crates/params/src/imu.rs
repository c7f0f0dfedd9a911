//! The terrain_pitch node's keys → the IMU error model and the published path.

use crate::error::ParamError;
use crate::reader::{Range, Reader};
use wl_model::sensor::ImuParams;
use wl_model::units::deg_to_rad;

/// The terrain_pitch node's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainPitchConfig {
    /// Noise, bias, delay and seed of the measured pitch.
    pub imu: ImuParams,
    /// Length of the terrain published ahead of the machine.
    pub path_horizon_m: f64,
    /// Spacing of the published poses.
    pub path_spacing_m: f64,
}

/// Reads the terrain_pitch node's keys.
pub fn read_terrain_pitch(r: &Reader) -> Result<TerrainPitchConfig, ParamError> {
    let imu = ImuParams {
        noise_std_rad: deg_to_rad(r.f64("noise_std_deg", Range::closed(0.0, 10.0))?),
        bias_rad: deg_to_rad(r.f64("bias_deg", Range::closed(-10.0, 10.0))?),
        delay_s: r.f64("delay_s", Range::closed(0.0, 1.0))?,
        seed: r.i64("seed", 0, i64::MAX)? as u64,
    };
    let path_horizon_m = r.f64("path_horizon_m", Range::positive(10_000.0))?;
    let path_spacing_m = r.f64("path_spacing_m", Range::closed(0.01, 100.0))?;
    Ok(TerrainPitchConfig {
        imu,
        path_horizon_m,
        path_spacing_m,
    })
}
