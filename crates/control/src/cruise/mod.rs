//! The cruise controller (thesis chapter 3): a discrete PID with a filtered
//! derivative, in parallel form on the speed error in km/h as the thesis's
//! Table 4 is (or in standard form, or on m/s, by parameter), three gain sets
//! scheduled on wheel-motor speed, bumpless transfer between them, anti-windup
//! against the stroke limits, a feedback authority limit, a low-pass speed
//! reference and feed-forward from the measured pitch.

mod gains;
mod reference;
mod step;

pub use gains::{region_for, ParallelGains, PidForm, PidGains, Region, SpeedErrorUnit};
pub use reference::{
    advance_reference, advance_reference_guarded, next_reference, restarted_reference,
};
pub use step::step;

use crate::guard::GuardParams;
use serde::{Deserialize, Serialize};

/// How the integrator is kept from winding up at the stroke limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AntiWindup {
    /// No protection (to show why it is needed).
    None,
    /// Feed the saturation excess back into the integrator (tracking time `Tt`).
    BackCalculation,
    /// Stop integrating while saturated in the error's direction.
    Conditional,
}

/// Which feed-forward the controller adds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeedForward {
    /// One constant per region times the pitch (thesis 3.10).
    RegionConstants,
    /// The steady-state model inverse at the current operating point.
    ModelInverse,
}

/// Cruise controller settings (SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CruiseParams {
    /// Gain regions in ascending, contiguous bands (Table 4).
    pub regions: Vec<Region>,
    /// How the regions' three gains combine.
    pub pid_form: PidForm,
    /// The unit the speed error is taken in.
    pub error_unit: SpeedErrorUnit,
    /// Hysteresis on the region edges, so measurement noise cannot chatter.
    pub region_hysteresis_rad_s: f64,
    /// Largest |feedback| stroke (thesis: 0.2).
    pub feedback_authority: f64,
    /// Smallest total stroke command.
    pub stroke_min: f64,
    /// Largest total stroke command.
    pub stroke_max: f64,
    /// Anti-windup method.
    pub anti_windup: AntiWindup,
    /// Back-calculation tracking time.
    pub tracking_time_s: f64,
    /// Time constant of the speed-reference low-pass (thesis 5.1).
    pub reference_time_constant_s: f64,
    /// Largest |acceleration| of the shaped reference.
    pub reference_max_accel_mps2: f64,
    /// Largest |jerk| of the shaped reference.
    pub reference_max_jerk_mps3: f64,
    /// Feed-forward form.
    pub feed_forward: FeedForward,
    /// Tire radius (speed from motor speed).
    pub wheel_radius_m: f64,
    /// Look-ahead settings (mode `predictive`).
    pub preview: crate::preview::PreviewParams,
    /// Input validation and fault reactions.
    pub guard: GuardParams,
    /// The service brake's share of braking (the controller commands it
    /// beside the stroke; [`crate::brake`]).
    #[serde(default = "crate::brake::BrakeParams::off")]
    pub service_brake: crate::brake::BrakeParams,
}

/// Controller state.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CruiseState {
    /// Shaped reference.
    pub reference_mps: f64,
    /// Its acceleration (the shaper limits its rate of change: jerk).
    pub reference_accel_mps2: f64,
    /// Integral term (in stroke units).
    pub integral: f64,
    /// Filtered derivative term (in stroke units).
    pub derivative: f64,
    /// Last measured speed (derivative on measurement).
    pub last_speed_mps: f64,
    /// Region in use.
    pub region: usize,
    /// Feedback output of the last tick.
    pub last_feedback: f64,
    /// Set once the first tick has run.
    pub started: bool,
    /// Direction of the last nonzero reference (+1 forwards, −1 backwards;
    /// 0 before any: forwards).
    #[serde(default)]
    pub direction: f64,
    /// The parameters changed since the last tick: the next tick transfers
    /// bumplessly, as across a region switch.
    #[serde(default)]
    pub retuned: bool,
    /// What the last bumpless transfer needed of the integrator beyond the
    /// feedback authority (signed; fading over `tracking_time_s`): the
    /// integrator may hold that much more, so the transfer is not undone
    /// by the anti-windup's clamp on the next tick.
    #[serde(default)]
    pub transfer_excess: f64,
}

/// One tick's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CruiseInput {
    /// Operator setpoint.
    pub setpoint_mps: f64,
    /// Mean wheel-motor speed.
    pub motor_speed_rad_s: f64,
    /// Measured pitch (the last reading while the IMU is stale).
    pub pitch_rad: f64,
    /// Measured engine speed (for the model-inverse feed-forward).
    pub engine_speed_rad_s: f64,
    /// Open-loop stroke from the optimiser.
    pub open_loop_stroke: f64,
    /// Add feedback.
    pub feedback: bool,
    /// Add feed-forward.
    pub feed_forward: bool,
    /// A feed-forward stroke made outside (the look-ahead's); when given it
    /// replaces the pitch feed-forward.
    pub feed_forward_stroke: Option<f64>,
    /// Share of the feed-forward applied (1; the guard fades it to 0 while
    /// the IMU is stale).
    pub ff_weight: f64,
}

/// One tick's outputs, every term visible.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CruiseOutput {
    /// Total stroke command.
    pub stroke: f64,
    /// Shaped reference.
    pub reference_mps: f64,
    /// Measured speed.
    pub speed_mps: f64,
    /// Proportional term.
    pub p: f64,
    /// Integral term.
    pub i: f64,
    /// Derivative term.
    pub d: f64,
    /// Feed-forward term.
    pub ff: f64,
    /// Region in use.
    pub region: usize,
    /// The stroke command hit a limit.
    pub saturated: bool,
}

impl CruiseState {
    /// A controller started while the machine moves at `speed_mps` with
    /// the optimiser at `open_loop_stroke` and the plant at `stroke`: the
    /// integrator takes the difference, so the first command equals the
    /// stroke in force (bumpless start).
    pub fn bumpless(p: &CruiseParams, speed_mps: f64, open_loop_stroke: f64, stroke: f64) -> Self {
        let n = speed_mps / p.wheel_radius_m;
        let fb = (stroke - open_loop_stroke).clamp(-p.feedback_authority, p.feedback_authority);
        Self {
            reference_mps: speed_mps,
            reference_accel_mps2: 0.0,
            integral: fb,
            derivative: 0.0,
            last_speed_mps: speed_mps,
            region: region_for(p, 0, n),
            last_feedback: fb,
            started: true,
            direction: if speed_mps < 0.0 { -1.0 } else { 1.0 },
            retuned: false,
            transfer_excess: 0.0,
        }
    }
}
