//! The two vehicle models (one wheel, four wheels with slip and load
//! transfer) and the wheels' speed ratios in a turn.

use super::{finite_or, smooth_sign, PlantInput, PlantState};
use crate::params::{PlantParams, VehicleParams};

/// Per-wheel ratio of contact-point path speed to the machine's mean path
/// speed, from the articulation angle (thesis 2.25-2.33): outer wheels run faster.
pub fn wheel_speed_ratios(p: &PlantParams, articulation_rad: f64) -> ([f64; 4], f64) {
    let v = &p.vehicle;
    let g = articulation_rad;
    if g.abs() < 1e-6 {
        return ([1.0; 4], 0.0);
    }
    let (lf, lr) = (v.front_axle_to_joint_m, v.rear_axle_to_joint_m);
    // Radii of the axle centres about the instantaneous centre.
    let rf = (lr + lf * g.cos()) / g.sin();
    let rr = (lf + lr * g.cos()) / g.sin();
    let b = 0.5 * v.track_width_m;
    // A left turn (g > 0) has the centre on the left: left wheels inside.
    let radii = [rf - b, rf + b, rr - b, rr + b].map(f64::abs);
    let mean = 0.5 * (rf.abs() + rr.abs());
    // Yaw rate per unit mean path speed: 1/mean radius, signed like g.
    (radii.map(|r| r / mean), g.signum() / mean)
}

/// What differs between the two vehicle models. [`step`] is generic over
/// it, so each model gets its own compiled step: the simplified one does its
/// per-wheel work once, without branching on the model at every use.
pub(super) trait Vehicle {
    /// How many wheels the model tells apart: the simplified model turns all
    /// four alike, so per-wheel work is done once and copied.
    const DISTINCT_WHEELS: usize;
    /// Advances the wheels and the body by `dt`; `brake_nm` is the
    /// service-brake torque applied to each wheel (a magnitude).
    #[allow(clippy::too_many_arguments)]
    fn advance(
        v: &VehicleParams,
        x: &PlantState,
        u: &PlantInput,
        loads: &Loads,
        motor_torque: &[f64; 4],
        brake_nm: &[f64; 4],
        ratios: &[f64; 4],
        dt: f64,
    ) -> VehicleStep;
}

/// The vehicle after one step: new speeds and what the tires did.
pub(super) struct VehicleStep {
    pub(super) speed_mps: f64,
    pub(super) wheel_speed_rad_s: [f64; 4],
    pub(super) slip: [f64; 4],
    pub(super) tire_force_n: [f64; 4],
    pub(super) normal_force_n: [f64; 4],
    pub(super) wheel_ground_speed_mps: [f64; 4],
    /// Service-brake torque on each wheel over the step, signed like the
    /// wheel's speed.
    pub(super) brake_torque_nm: [f64; 4],
}

/// A friction brake of `torque_nm` on a wheel turning at `w` (rim speed
/// `w·r`): its torque, signed like `w`, and that torque's derivative by `w`.
/// It is a smooth Coulomb friction, built up over the same speed as the
/// rolling resistance, so the wheel equation stays linearly implicit where
/// a stopping wheel makes it stiff; a braked machine on a slope creeps at
/// a small fraction of that speed instead of sticking.
#[inline]
fn brake_friction(torque_nm: f64, w: f64, r: f64, smoothing_mps: f64) -> (f64, f64) {
    let (sg, dsg) = smooth_sign(w * r, smoothing_mps);
    (torque_nm * sg, torque_nm * dsg * r)
}

/// Terrain and body forces common to both vehicle models.
pub(super) struct Loads {
    /// Weight, `m·g`.
    pub(super) mg: f64,
    pub(super) cos_p: f64,
    /// Weight component along the path, uphill positive.
    pub(super) grade_force: f64,
    /// Aerodynamic drag and any external resistance (a pile), at the old speed.
    pub(super) drag: f64,
}

/// The simplified model: one wheel carrying the whole machine, no slip (thesis 2.9).
pub(super) struct OneWheel;

impl Vehicle for OneWheel {
    const DISTINCT_WHEELS: usize = 1;

    #[inline]
    fn advance(
        v: &VehicleParams,
        x: &PlantState,
        _u: &PlantInput,
        loads: &Loads,
        motor_torque: &[f64; 4],
        brake_nm: &[f64; 4],
        _ratios: &[f64; 4],
        dt: f64,
    ) -> VehicleStep {
        let r = v.wheel_radius_m;
        let j_eq = v.mass_kg * r * r + 4.0 * v.wheel_inertia_kg_m2;
        let (sg, _) = smooth_sign(x.speed_mps, v.rolling_smoothing_speed_mps);
        let rolling = v.rolling_resistance * loads.mg * loads.cos_p * sg;
        let torque: f64 = motor_torque.iter().sum();
        let w = x.wheel_speed_rad_s[0];
        let driven = torque - r * (loads.grade_force + rolling + loads.drag);
        let brake: f64 = brake_nm.iter().sum();
        let (w_new, brake_torque) = if brake > 0.0 {
            // Linearly implicit in the brake, the stiff term near standstill.
            let (t_b, dt_b) = brake_friction(brake, w, r, v.rolling_smoothing_speed_mps);
            let k = dt / j_eq;
            let w_new = (w + k * (driven - t_b + dt_b * w)) / (1.0 + k * dt_b);
            (w_new, t_b + dt_b * (w_new - w))
        } else {
            (w + dt / j_eq * driven, 0.0)
        };
        let speed = r * w_new;
        VehicleStep {
            speed_mps: speed,
            wheel_speed_rad_s: [w_new; 4],
            slip: [0.0; 4],
            tire_force_n: [(torque / r - rolling) / 4.0; 4],
            normal_force_n: [loads.mg * loads.cos_p / 4.0; 4],
            wheel_ground_speed_mps: [speed; 4],
            brake_torque_nm: [0.25 * brake_torque; 4],
        }
    }
}

/// The elaborated model: four wheels with load transfer, tire slip and
/// articulated steering (thesis 2.10-2.11), the tire contact linearly implicit.
pub(super) struct FourWheels;

impl Vehicle for FourWheels {
    const DISTINCT_WHEELS: usize = 4;

    #[inline]
    fn advance(
        v: &VehicleParams,
        x: &PlantState,
        u: &PlantInput,
        loads: &Loads,
        motor_torque: &[f64; 4],
        brake_nm: &[f64; 4],
        ratios: &[f64; 4],
        dt: f64,
    ) -> VehicleStep {
        let r = v.wheel_radius_m;
        let Loads {
            mg,
            cos_p,
            grade_force,
            drag,
        } = *loads;
        let wheelbase = v.cog_to_front_axle_m + v.cog_to_rear_axle_m;
        let along = grade_force + v.mass_kg * finite_or(x.accel_mps2, 0.0);
        let fz_front =
            ((mg * cos_p * v.cog_to_rear_axle_m - along * v.cog_height_m) / wheelbase).max(0.0);
        let fz_rear =
            ((mg * cos_p * v.cog_to_front_axle_m + along * v.cog_height_m) / wheelbase).max(0.0);
        let fz = [0.5 * fz_front, 0.5 * fz_front, 0.5 * fz_rear, 0.5 * fz_rear];
        let tire = &v.tire;
        let jw_dt = v.wheel_inertia_kg_m2 / dt;
        let mut slip = [0.0; 4];
        let (mut alpha, mut beta) = ([0.0; 4], [0.0; 4]);
        let (mut f0, mut df, mut dv0) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        let (mut t_brake, mut dt_brake) = ([0.0; 4], [0.0; 4]);
        for i in 0..4 {
            // Driving straight, the two wheels of an axle see the same
            // inputs bit for bit: the right one takes the left one's
            // results (the tire curve's atan, sin and cos are most of this
            // loop). Compared as bits, so a -0 or a NaN is never taken for
            // its twin.
            let same = |a: &[f64; 4]| a[i].to_bits() == a[i - 1].to_bits();
            if i % 2 == 1
                && same(ratios)
                && same(&x.wheel_speed_rad_s)
                && same(&u.friction)
                && same(&fz)
                && same(motor_torque)
                && same(brake_nm)
            {
                slip[i] = slip[i - 1];
                f0[i] = f0[i - 1];
                df[i] = df[i - 1];
                dv0[i] = dv0[i - 1];
                t_brake[i] = t_brake[i - 1];
                dt_brake[i] = dt_brake[i - 1];
                alpha[i] = alpha[i - 1];
                beta[i] = beta[i - 1];
                continue;
            }
            let ground = ratios[i] * x.speed_mps;
            let slip_dv = r * x.wheel_speed_rad_s[i] - ground;
            let denom = ground.abs().max(tire.slip_speed_floor_mps);
            let s = slip_dv / denom;
            let mu = finite_or(u.friction[i], 0.0).max(0.0);
            let peak = fz[i] * mu * tire.d;
            let bs = tire.b * s;
            let phi = tire.c * bs.atan();
            f0[i] = peak * phi.sin();
            // dF/d(slip velocity); the falling branch past the peak is left
            // explicit, so the implicit denominator never shrinks.
            df[i] = (peak * phi.cos() * tire.c * tire.b / (1.0 + bs * bs) / denom).max(0.0);
            dv0[i] = slip_dv;
            slip[i] = s;
            let (sg, dsg) = smooth_sign(x.wheel_speed_rad_s[i] * r, v.rolling_smoothing_speed_mps);
            let mut t_roll = r * v.rolling_resistance * fz[i] * sg;
            let mut dt_roll = r * v.rolling_resistance * fz[i] * dsg * r;
            if brake_nm[i] > 0.0 {
                // The brake is a friction like the rolling resistance,
                // linearly implicit with it.
                (t_brake[i], dt_brake[i]) = brake_friction(
                    brake_nm[i],
                    x.wheel_speed_rad_s[i],
                    r,
                    v.rolling_smoothing_speed_mps,
                );
                t_roll += t_brake[i];
                dt_roll += dt_brake[i];
            }
            let den = jw_dt + dt_roll + r * r * df[i];
            alpha[i] =
                ((jw_dt + dt_roll) * x.wheel_speed_rad_s[i] + motor_torque[i] - t_roll - r * f0[i]
                    + r * df[i] * dv0[i])
                    / den;
            beta[i] = r * df[i] * ratios[i] / den;
        }
        let m_dt = v.mass_kg / dt;
        let mut lhs = m_dt;
        let mut rhs = m_dt * x.speed_mps - grade_force - drag;
        for i in 0..4 {
            lhs += ratios[i] * ratios[i] * df[i] - ratios[i] * df[i] * r * beta[i];
            rhs += ratios[i] * (f0[i] - df[i] * dv0[i] + df[i] * r * alpha[i]);
        }
        let speed = rhs / lhs;
        let mut wheel_speed = [0.0; 4];
        let (mut tire_force, mut ground_speed) = ([0.0; 4], [0.0; 4]);
        let mut brake_torque = [0.0; 4];
        for i in 0..4 {
            wheel_speed[i] = alpha[i] + beta[i] * speed;
            let dv_new = r * wheel_speed[i] - ratios[i] * speed;
            tire_force[i] = f0[i] + df[i] * (dv_new - dv0[i]);
            ground_speed[i] = ratios[i] * speed;
            brake_torque[i] = t_brake[i] + dt_brake[i] * (wheel_speed[i] - x.wheel_speed_rad_s[i]);
        }
        VehicleStep {
            speed_mps: speed,
            wheel_speed_rad_s: wheel_speed,
            slip,
            tire_force_n: tire_force,
            normal_force_n: fz,
            wheel_ground_speed_mps: ground_speed,
            brake_torque_nm: brake_torque,
        }
    }
}
