//! The joint fit of the plant's free sizes (motor and pump displacement,
//! line volume, and optionally the rolling resistance) to the facts the
//! thesis states about its machine: the level-ground and ramp pressures,
//! the top speeds, the part-load speed and the natural frequency of its own
//! linear plant (recovered from its poles, [`crate::thesis_plant`]).
//!
//! The thesis fixes only the ratio of the displacements; the sizes were
//! chosen one fact at a time. Fitting them together shows which facts agree
//! and by how much. Each figure is the plant's steady state (or its
//! two-state linearisation, pressure and motor speed, the thesis's states)
//! worked out from the same efficiency tables the step uses, so an
//! evaluation takes microseconds and a fit a few milliseconds; a test
//! holds it against settled runs of `wl_model::step`.

mod report;
mod steady;
mod targets;

pub use report::markdown;
use steady::{dp_for_torque, load_torque_nm};
pub use steady::{engine_for_speed, steady_at_speed, steady_at_stroke, two_state, Steady};
pub use targets::thesis_targets;

use nalgebra::{DMatrix, DVector};
use wl_model::units::{deg_to_rad, kmh_to_mps, mps_to_kmh, pa_to_bar, rpm_to_rad_s};
use wl_model::PlantParams;

/// What a target measures on the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantity {
    /// Steady differential pressure (bar) at `speed_kmh` on a `grade_deg` slope.
    DpBar {
        /// Speed held.
        speed_kmh: f64,
        /// Grade, uphill positive.
        grade_deg: f64,
    },
    /// Steady speed (km/h) on level ground at a fixed stroke and engine speed.
    SpeedKmh {
        /// Pump stroke, 0..1.
        stroke: f64,
        /// Engine governor setpoint.
        engine_rpm: f64,
        /// Motors at half displacement.
        half_displacement: bool,
    },
    /// Natural frequency (rad/s) of the two-state linear plant (pressure,
    /// motor speed; engine speed held) at `speed_kmh` on level ground, the
    /// engine at the lowest governed speed that needs at most `stroke_max`.
    NaturalFrequency {
        /// Speed of the operating point.
        speed_kmh: f64,
        /// Largest stroke before the engine speed is raised (the optimiser's 0.8).
        stroke_max: f64,
    },
}

/// One fact the fit aims at.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// What it is, for the table.
    pub name: String,
    /// What is measured.
    pub quantity: Quantity,
    /// The thesis's value.
    pub value: f64,
    /// How far off still counts as met; the residual is weighed by it.
    pub tolerance: f64,
}

/// A plant parameter the fit may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Free {
    /// `machine.motor.displacement_cc`.
    MotorDisplacement,
    /// `machine.pump.displacement_cc`.
    PumpDisplacement,
    /// `machine.circuit.line_volume_l`.
    LineVolume,
    /// `machine.vehicle.rolling_resistance`.
    RollingResistance,
}

impl Free {
    /// The parameter's key in config/iha_machine.yaml.
    pub fn key(self) -> &'static str {
        match self {
            Free::MotorDisplacement => "machine.motor.displacement_cc",
            Free::PumpDisplacement => "machine.pump.displacement_cc",
            Free::LineVolume => "machine.circuit.line_volume_l",
            Free::RollingResistance => "machine.vehicle.rolling_resistance",
        }
    }

    /// The value in the key's unit.
    pub fn get(self, p: &PlantParams) -> f64 {
        let cc = 2.0 * std::f64::consts::PI * 1e6;
        match self {
            Free::MotorDisplacement => p.motor.displacement_m3_per_rad * cc,
            Free::PumpDisplacement => p.pump.displacement_m3_per_rad * cc,
            Free::LineVolume => p.circuit.line_volume_m3 * 1e3,
            Free::RollingResistance => p.vehicle.rolling_resistance,
        }
    }

    /// Sets the value, given in the key's unit.
    pub fn set(self, p: &mut PlantParams, v: f64) {
        let cc = 2.0 * std::f64::consts::PI * 1e6;
        match self {
            Free::MotorDisplacement => p.motor.displacement_m3_per_rad = v / cc,
            Free::PumpDisplacement => p.pump.displacement_m3_per_rad = v / cc,
            Free::LineVolume => p.circuit.line_volume_m3 = v * 1e-3,
            Free::RollingResistance => p.vehicle.rolling_resistance = v,
        }
    }
}

/// What the plant `p` gives for `q`.
pub fn evaluate(p: &PlantParams, q: &Quantity) -> f64 {
    match *q {
        Quantity::DpBar {
            speed_kmh,
            grade_deg,
        } => {
            let v = kmh_to_mps(speed_kmh);
            let n = v / p.vehicle.wheel_radius_m;
            let t = load_torque_nm(p, v, deg_to_rad(grade_deg));
            pa_to_bar(dp_for_torque(p, p.motor.displacement_m3_per_rad, t, n))
        }
        Quantity::SpeedKmh {
            stroke,
            engine_rpm,
            half_displacement,
        } => {
            let s = steady_at_stroke(p, stroke, rpm_to_rad_s(engine_rpm), 0.0, half_displacement);
            mps_to_kmh(s.motor_rad_s * p.vehicle.wheel_radius_m)
        }
        Quantity::NaturalFrequency {
            speed_kmh,
            stroke_max,
        } => {
            let v = kmh_to_mps(speed_kmh);
            let e = engine_for_speed(p, v, stroke_max);
            let (_, a0) = two_state(p, &steady_at_speed(p, v, e, 0.0));
            a0.max(0.0).sqrt()
        }
    }
}

/// One target's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The target.
    pub target: Target,
    /// The plant's value before the fit.
    pub before: f64,
    /// The fitted plant's value.
    pub fitted: f64,
}

impl Outcome {
    /// Fitted minus the thesis's value.
    pub fn residual(&self) -> f64 {
        self.fitted - self.target.value
    }
    /// Whether the fitted value is within the target's tolerance.
    pub fn met(&self) -> bool {
        self.residual().abs() <= self.target.tolerance
    }
}

/// A finished fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The parameters moved: key, value before, fitted value.
    pub parameters: Vec<(Free, f64, f64)>,
    /// Each target before and after.
    pub outcomes: Vec<Outcome>,
    /// The fitted plant.
    pub plant: PlantParams,
    /// Sum of squared weighted residuals (residual / tolerance).
    pub cost: f64,
}

fn residuals(p: &PlantParams, targets: &[Target]) -> DVector<f64> {
    DVector::from_iterator(
        targets.len(),
        targets
            .iter()
            .map(|t| (evaluate(p, &t.quantity) - t.value) / t.tolerance),
    )
}

fn with(p: &PlantParams, free: &[Free], log_x: &DVector<f64>) -> PlantParams {
    let mut q = p.clone();
    for (f, x) in free.iter().zip(log_x.iter()) {
        f.set(&mut q, x.exp());
    }
    q
}

/// Least squares of the residuals weighed by their tolerances over the
/// logarithms of the `free` parameters (Levenberg-Marquardt, forward
/// differences), starting from `p`'s values.
pub fn fit(p: &PlantParams, targets: &[Target], free: &[Free]) -> Fit {
    let mut x = DVector::from_iterator(free.len(), free.iter().map(|f| f.get(p).ln()));
    let mut r = residuals(&with(p, free, &x), targets);
    let mut cost = r.norm_squared();
    let mut lambda = 1e-3;
    for _ in 0..200 {
        let mut jac = DMatrix::zeros(targets.len(), free.len());
        for k in 0..free.len() {
            let mut xk = x.clone();
            xk[k] += 1e-6;
            let rk = residuals(&with(p, free, &xk), targets);
            jac.set_column(k, &((rk - &r) / 1e-6));
        }
        let jtj = jac.transpose() * &jac;
        let g = jac.transpose() * &r;
        let mut improved = false;
        for _ in 0..20 {
            let mut a = jtj.clone();
            for k in 0..free.len() {
                a[(k, k)] += lambda * (1.0 + jtj[(k, k)]);
            }
            let Some(step) = a.lu().solve(&(-&g)) else {
                lambda *= 10.0;
                continue;
            };
            let xn = &x + &step;
            let rn = residuals(&with(p, free, &xn), targets);
            let cn = rn.norm_squared();
            if cn.is_finite() && cn < cost {
                let done = (cost - cn) < 1e-12 * (1.0 + cost) || step.norm() < 1e-10;
                (x, r, cost) = (xn, rn, cn);
                lambda = (lambda * 0.3).max(1e-12);
                improved = !done;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    let plant = with(p, free, &x);
    Fit {
        parameters: free.iter().map(|f| (*f, f.get(p), f.get(&plant))).collect(),
        outcomes: targets
            .iter()
            .map(|t| Outcome {
                target: t.clone(),
                before: evaluate(p, &t.quantity),
                fitted: evaluate(&plant, &t.quantity),
            })
            .collect(),
        plant,
        cost,
    }
}
