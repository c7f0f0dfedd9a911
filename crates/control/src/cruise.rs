//! The cruise controller (thesis chapter 3): a discrete PID with a filtered
//! derivative, in parallel form on the speed error in km/h as the thesis's
//! Table 4 is (or in standard form, or on m/s, by parameter), three gain sets
//! scheduled on wheel-motor speed, bumpless transfer between them, anti-windup
//! against the stroke limits, a feedback authority limit, a low-pass speed
//! reference and feed-forward from the measured pitch.

use crate::guard::{overspeed_decel_scale, GuardParams};
use crate::inverse::SteadyInverse;
use serde::{Deserialize, Serialize};

/// How a gain set's three numbers combine (the thesis's Table 4 heads its
/// columns "Kp, Ti, Td", but its numbers are the parallel form's: the zeros
/// of that C(s) are the closed-loop zeros it lists).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PidForm {
    /// `C(s) = Kp + Ki/s + Kd s/(Tf s + 1)`, MATLAB's `pid(Kp, Ki, Kd, Tf)`:
    /// the second number is Ki, the third Kd.
    Parallel,
    /// `C(s) = Kp (1 + 1/(Ti s) + Td s/(Tf s + 1))`: the second number is Ti
    /// in s, the third Td in s.
    Standard,
}

/// The unit the speed error is taken in before the gains act on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedErrorUnit {
    /// km/h (the thesis: its plant gains, ≈ 8.8 and 15.4 per unit stroke,
    /// only fit a speed in km/h).
    Kmh,
    /// m/s.
    Mps,
}

impl SpeedErrorUnit {
    /// Error units per m/s of speed error.
    pub fn per_mps(self) -> f64 {
        match self {
            Self::Kmh => 3.6,
            Self::Mps => 1.0,
        }
    }
}

/// One gain set as configured: Table 4's row, read by [`PidForm`] on the
/// error in [`SpeedErrorUnit`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PidGains {
    /// Proportional gain, stroke per unit of speed error.
    pub kp: f64,
    /// Table 4's "Ti" column: Ki (stroke per unit error and second) in
    /// parallel form, the integral time Ti in s in standard form.
    pub ti: f64,
    /// Table 4's "Td" column: Kd (stroke·s per unit error) in parallel form,
    /// the derivative time Td in s in standard form.
    pub td: f64,
    /// Derivative filter time constant (thesis: "filter coefficient" 0.04).
    pub tf_s: f64,
}

/// A gain set in SI, parallel form on the error in m/s:
/// `C(s) = kp + ki/s + kd s/(tf s + 1)`. What the controller computes with,
/// whatever form and unit the configuration states.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ParallelGains {
    /// Stroke per m/s of error.
    pub kp_per_mps: f64,
    /// Stroke per m of integrated error (per m/s and second).
    pub ki_per_m: f64,
    /// Stroke per m/s² of error rate (stroke·s per m/s).
    pub kd_s2_per_m: f64,
    /// Derivative filter time constant.
    pub tf_s: f64,
}

impl PidGains {
    /// The gains in SI parallel form. A standard-form Ti of 0 or below
    /// gives no integral action rather than an infinite one.
    pub fn parallel(&self, form: PidForm, unit: SpeedErrorUnit) -> ParallelGains {
        let k = unit.per_mps();
        let (kp, ki, kd) = match form {
            PidForm::Parallel => (self.kp, self.ti, self.td),
            PidForm::Standard => (
                self.kp,
                if self.ti > 0.0 {
                    self.kp / self.ti
                } else {
                    0.0
                },
                self.kp * self.td,
            ),
        };
        ParallelGains {
            kp_per_mps: kp * k,
            ki_per_m: ki * k,
            kd_s2_per_m: kd * k,
            tf_s: self.tf_s,
        }
    }
}

/// A scheduling region: gains used while the motor speed is in `[lo, hi)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Region {
    /// Lower edge of the band (motor speed).
    pub lo_rad_s: f64,
    /// Upper edge of the band (motor speed).
    pub hi_rad_s: f64,
    /// Gains.
    pub gains: PidGains,
    /// Thesis-style feed-forward constant: stroke per radian of pitch.
    pub ff_per_rad: f64,
}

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

impl CruiseParams {
    /// Region `i`'s gains in SI parallel form (none outside the table).
    pub fn gains(&self, i: usize) -> ParallelGains {
        self.regions.get(i).map_or(
            ParallelGains {
                tf_s: 1.0,
                ..Default::default()
            },
            |r| r.gains.parallel(self.pid_form, self.error_unit),
        )
    }
}

/// Region index for motor speed `n`, keeping `current` inside its band
/// widened by the hysteresis.
pub fn region_for(p: &CruiseParams, current: usize, n: f64) -> usize {
    let n = n.abs();
    if let Some(r) = p.regions.get(current) {
        let h = p.region_hysteresis_rad_s;
        let lo_ok = current == 0 || n >= r.lo_rad_s - h;
        let hi_ok = current + 1 == p.regions.len() || n < r.hi_rad_s + h;
        if lo_ok && hi_ok {
            return current;
        }
    }
    p.regions
        .iter()
        .position(|r| n < r.hi_rad_s)
        .unwrap_or(p.regions.len().saturating_sub(1))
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
        }
    }
}

/// The state with its reference advanced one tick toward `setpoint_mps`:
/// a first-order approach (time constant `reference_time_constant_s`) whose
/// acceleration and jerk are limited, so a step from 0 to full speed is
/// shaped, not obeyed. The optimiser uses it too, so both act on the same speed.
pub fn advance_reference(
    p: &CruiseParams,
    x: &CruiseState,
    setpoint_mps: f64,
    speed_mps: f64,
    dt_s: f64,
) -> CruiseState {
    advance_reference_guarded(p, x, setpoint_mps, speed_mps, f64::NAN, dt_s)
}

/// [`advance_reference`] with the overspeed guard: at engine speed
/// `engine_speed_rad_s` the deceleration limit is scaled by
/// [`overspeed_decel_scale`] (NaN: no guard), so the pump cannot drive the
/// engine past its limit while the machine slows down.
pub fn advance_reference_guarded(
    p: &CruiseParams,
    x: &CruiseState,
    setpoint_mps: f64,
    speed_mps: f64,
    engine_speed_rad_s: f64,
    dt_s: f64,
) -> CruiseState {
    let decel_max =
        p.reference_max_accel_mps2 * overspeed_decel_scale(&p.guard, engine_speed_rad_s);
    let accel_max = p.reference_max_accel_mps2;
    let mut n = x.clone();
    let (v, a) = if x.started {
        (x.reference_mps, x.reference_accel_mps2)
    } else {
        (start_reference(setpoint_mps, speed_mps), 0.0)
    };
    let setpoint = if setpoint_mps.is_finite() {
        setpoint_mps
    } else {
        v
    };
    let gap = setpoint - v;
    let wanted = if p.reference_time_constant_s > 0.0 {
        gap / p.reference_time_constant_s
    } else {
        gap / dt_s
    };
    // Both directions: slowing down (toward standstill) is limited by the
    // deceleration limit the overspeed guard cuts, speeding up (away from
    // it, forwards or backwards) by the acceleration limit. A direction
    // change passes through standstill under both (a shuttle).
    let (lo, hi) = if v > 0.0 {
        (-decel_max, accel_max)
    } else if v < 0.0 {
        (-accel_max, decel_max)
    } else {
        (-accel_max, accel_max)
    };
    let wanted = wanted.clamp(lo, hi);
    let jerk = p.reference_max_jerk_mps3 * dt_s;
    let mut accel = a + (wanted - a).clamp(-jerk, jerk);

    let mut next = v + accel * dt_s;
    // Never shoot past the setpoint: arrive and stop accelerating.
    if gap * (setpoint - next) < 0.0 || gap == 0.0 {
        next = setpoint;
        accel = 0.0;
    }
    n.reference_mps = next;
    n.reference_accel_mps2 = accel;
    n.started = true;
    n
}

/// A reference put back on a machine moving at `speed_mps` with
/// `accel_mps2` (a controller tracking the stroke it is given, as after a
/// state loss): it takes up the speed and the acceleration, so the error
/// and its rate are zero and the derivative, which acts on the error, sees
/// no step (at zero acceleration on a machine the safe stop still brakes at
/// about 1 m/s², Table 4's Kd turns that rate of error into 0.24 stroke in
/// a tick). Rolling against the setpoint's direction it starts at
/// standstill, at rest (as a started reference does).
pub fn restarted_reference(setpoint_mps: f64, speed_mps: f64, accel_mps2: f64) -> CruiseState {
    let reference_mps = start_reference(setpoint_mps, speed_mps);
    let moving_on = reference_mps == speed_mps && accel_mps2.is_finite();
    CruiseState {
        reference_mps,
        reference_accel_mps2: if moving_on { accel_mps2 } else { 0.0 },
        last_speed_mps: speed_mps,
        started: true,
        ..CruiseState::default()
    }
}

/// Where a (re)started reference begins: at the measured speed, unless the
/// machine rolls against the setpoint's direction (it springs back after a
/// hard hydrostatic stop, or a grade pulls it back); then at standstill, so
/// the reference never starts by pointing away from where the operator
/// wants to go.
fn start_reference(setpoint_mps: f64, speed_mps: f64) -> f64 {
    if !speed_mps.is_finite() {
        0.0
    } else if setpoint_mps > 0.0 {
        speed_mps.max(0.0)
    } else if setpoint_mps < 0.0 {
        speed_mps.min(0.0)
    } else {
        speed_mps
    }
}

/// The shaped reference after one more tick (see [`advance_reference`]).
pub fn next_reference(
    p: &CruiseParams,
    x: &CruiseState,
    setpoint_mps: f64,
    speed_mps: f64,
    dt_s: f64,
) -> f64 {
    advance_reference(p, x, setpoint_mps, speed_mps, dt_s).reference_mps
}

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
    let mut integral = x.integral;
    if region_now != x.region || x.retuned {
        // Bumpless transfer: the integrator absorbs the change of P and D so
        // the feedback output is continuous across the switch (of region,
        // or of the gains themselves).
        integral = x.last_feedback - prop - d;
    }
    let unsat_fb = prop + integral + d;
    let fb = unsat_fb.clamp(-p.feedback_authority, p.feedback_authority);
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
        _ => integral.clamp(-p.feedback_authority, p.feedback_authority),
    };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preview::PreviewParams;

    fn params() -> CruiseParams {
        let gains = PidGains {
            kp: 0.7,
            ti: 3.0,
            td: 0.3,
            tf_s: 0.04,
        };
        CruiseParams {
            regions: vec![Region {
                lo_rad_s: 0.0,
                hi_rad_s: 100.0,
                gains,
                ff_per_rad: 1.6,
            }],
            pid_form: PidForm::Standard,
            error_unit: SpeedErrorUnit::Mps,
            region_hysteresis_rad_s: 0.1,
            feedback_authority: 0.2,
            stroke_min: -1.0,
            stroke_max: 1.0,
            anti_windup: AntiWindup::BackCalculation,
            tracking_time_s: 1.0,
            reference_time_constant_s: 1.0,
            reference_max_accel_mps2: 1.0,
            reference_max_jerk_mps3: 2.0,
            feed_forward: FeedForward::RegionConstants,
            wheel_radius_m: 0.65,
            preview: PreviewParams {
                horizon_s: 3.0,
                sample_s: 0.1,
                stroke_lead_s: 0.1,
                engine_margin_s: 0.5,
                nominal_friction: 0.8,
            },
            guard: GuardParams::inactive(),
        }
    }

    /// The shaped reference from `from` toward `to`, 10 ms ticks.
    fn shaped(p: &CruiseParams, from: f64, to: f64, seconds: f64) -> Vec<(f64, f64)> {
        let mut x = advance_reference(p, &CruiseState::default(), from, from, 0.01);
        let mut out = Vec::new();
        for _ in 0..(seconds / 0.01) as usize {
            x = advance_reference(p, &x, to, from, 0.01);
            out.push((x.reference_mps, x.reference_accel_mps2));
        }
        out
    }

    #[test]
    fn a_shuttle_reference_is_the_mirror_image_and_crosses_standstill_once() {
        let p = params();
        let fwd_to_back = shaped(&p, 3.0, -3.0, 12.0);
        let back_to_fwd = shaped(&p, -3.0, 3.0, 12.0);
        for (a, b) in fwd_to_back.iter().zip(&back_to_fwd) {
            assert_eq!(a.0, -b.0);
            assert!(a.1.abs() <= p.reference_max_accel_mps2);
        }
        for w in fwd_to_back.windows(2) {
            assert!((w[1].1 - w[0].1).abs() <= p.reference_max_jerk_mps3 * 0.01 + 1e-12);
        }
        let crossings = fwd_to_back
            .windows(2)
            .filter(|w| w[0].0 > 0.0 && w[1].0 <= 0.0);
        assert_eq!(crossings.count(), 1);
        let end = fwd_to_back.last().map_or(0.0, |x| x.0);
        assert!((end + 3.0).abs() < 2e-3, "arrives backwards: {end}");
    }

    #[test]
    fn the_overspeed_guard_cuts_the_deceleration_in_both_directions_only() {
        let mut p = params();
        p.guard.overspeed_start_rad_s = 230.0;
        p.guard.overspeed_hold_rad_s = 240.0;
        for dir in [1.0, -1.0] {
            let mut x = advance_reference(&p, &CruiseState::default(), 3.0 * dir, 3.0 * dir, 0.01);
            // Slowing down with the engine at the hold speed: not at all.
            for _ in 0..100 {
                x = advance_reference_guarded(&p, &x, 0.0, 3.0 * dir, 245.0, 0.01);
            }
            assert_eq!(x.reference_mps, 3.0 * dir, "held ({dir})");
            // Speeding up in the direction of travel is not engine braking.
            for _ in 0..100 {
                x = advance_reference_guarded(&p, &x, 5.0 * dir, 3.0 * dir, 245.0, 0.01);
            }
            assert!(x.reference_mps * dir > 3.5, "accelerates ({dir})");
        }
    }
}
