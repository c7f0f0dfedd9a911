//! What the plant publishes of the world: the snapshot the state topics
//! carry, the `/joint_states` sample the controllers read, and `/odom`.

use crate::{Stamp, StateSample};
use wl_sim::World;

/// The world's state as the state topics carry it, taken when it goes
/// out (a composed run publishes it on DDS after the world moved on).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantSnapshot {
    /// Simulated time.
    pub t_s: f64,
    /// The plant state.
    pub state: wl_model::PlantState,
    /// The outputs of the last step.
    pub output: wl_model::PlantOutput,
    /// Wheel angles.
    pub wheel_angle_rad: [f64; 4],
    /// Articulation angle.
    pub articulation_rad: f64,
    /// Articulation rate over the last step.
    pub articulation_rate_rad_s: f64,
    /// Swash-plate rate over the last step, fraction of stroke per second.
    pub swash_rate_per_s: f64,
    /// Terrain elevation under the machine.
    pub elevation_m: f64,
    /// The true pitch (grade) of the machine.
    pub pitch_rad: f64,
    /// Yaw rate.
    pub yaw_rate_rad_s: f64,
}

/// The world's state now, as the state topics carry it.
pub fn snapshot(w: &World) -> PlantSnapshot {
    let x = w.state();
    let (_, yaw_per_m) = wl_model::wheel_speed_ratios(w.plant(), w.input().articulation_rad);
    PlantSnapshot {
        t_s: w.time_s(),
        state: x.clone(),
        output: w.output().clone(),
        wheel_angle_rad: w.wheel_angle_rad(),
        articulation_rad: w.input().articulation_rad,
        articulation_rate_rad_s: w.articulation_rate_rad_s(),
        swash_rate_per_s: w.swash_rate_per_s(),
        elevation_m: w.scenario().terrain.elevation_m(x.distance_m),
        pitch_rad: w.pitch_rad(),
        yaw_rate_rad_s: yaw_per_m * x.speed_mps,
    }
}

/// What `/odom` carries that the other nodes read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdomSample {
    /// The state's stamp.
    pub stamp: Stamp,
    /// Speed along the path.
    pub speed_mps: f64,
    /// The true grade under the machine.
    pub grade_rad: f64,
    /// Heading.
    pub yaw_rad: f64,
}

/// The world's state as the controllers read it from `/joint_states`
/// (wheel-motor, engine speed, Δp and stroke; the rest filled in by them).
pub fn state_sample(w: &World) -> StateSample {
    let x = w.state();
    let stamp = Stamp::from_secs(w.time_s());
    StateSample {
        stamp,
        input: Some(wl_sim::PlantReading {
            t_s: stamp.secs(),
            setpoint: (),
            motor_speed_rad_s: x.wheel_speed_rad_s,
            engine_speed_rad_s: x.engine_speed_rad_s,
            dp_pa: w.output().dp_pa,
            pitch_rad: 0.0,
            distance_m: f64::NAN,
            stroke: x.stroke,
            imu_age_s: 0.0,
            state_fresh: true,
        })
        .filter(|u| {
            u.motor_speed_rad_s.iter().all(|v| v.is_finite())
                && [u.engine_speed_rad_s, u.dp_pa, u.stroke]
                    .iter()
                    .all(|v| v.is_finite())
        }),
    }
}

/// The world's state as `/odom` carries it.
pub fn odom_sample(w: &World) -> OdomSample {
    OdomSample {
        stamp: Stamp::from_secs(w.time_s()),
        speed_mps: w.state().speed_mps,
        grade_rad: w.pitch_rad(),
        yaw_rad: w.state().yaw_rad,
    }
}
