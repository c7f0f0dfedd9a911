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

use nalgebra::{DMatrix, DVector};
use wl_model::units::{deg_to_rad, kmh_to_mps, mps_to_kmh, pa_to_bar, rpm_to_rad_s, GRAVITY_M_S2};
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

/// Steady state of the drive: what the efficiency tables and the load give
/// once every derivative is zero (simplified vehicle, no slip).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steady {
    /// Differential pressure.
    pub dp_pa: f64,
    /// Motor (wheel) speed.
    pub motor_rad_s: f64,
    /// Engine speed (the governor's setpoint less its droop).
    pub engine_rad_s: f64,
    /// Pump stroke.
    pub stroke: f64,
}

fn motor_eta_hm(p: &PlantParams, dp: f64, n: f64) -> f64 {
    p.motor.hydromechanical_efficiency.eval(dp.abs(), n.abs())
}

/// Load torque on one motor at `v` on `grade` (rolling resistance, grade, drag).
fn load_torque_nm(p: &PlantParams, v_mps: f64, grade_rad: f64) -> f64 {
    let vp = &p.vehicle;
    let mg = vp.mass_kg * GRAVITY_M_S2;
    let drag = 0.5 * vp.air_density_kg_m3 * vp.drag_area_m2 * v_mps * v_mps;
    vp.wheel_radius_m * (mg * (grade_rad.sin() + vp.rolling_resistance * grade_rad.cos()) + drag)
        / 4.0
}

/// The pressure at which a motor of displacement `dm` gives `torque` at speed `n`.
fn dp_for_torque(p: &PlantParams, dm: f64, torque: f64, n: f64) -> f64 {
    let mut dp = torque / (dm * 0.9);
    for _ in 0..100 {
        let next = torque / (dm * motor_eta_hm(p, dp, n));
        if (next - dp).abs() < 1e-3 {
            return next;
        }
        dp = next;
    }
    dp
}

/// Engine speed under the pump's torque with the governor at `cmd`.
fn engine_speed(p: &PlantParams, cmd_rad_s: f64, stroke: f64, dp: f64) -> f64 {
    let e = &p.engine;
    let pump = stroke * p.pump.displacement_m3_per_rad * dp / p.pump.hydromechanical_efficiency;
    let cmd = cmd_rad_s.clamp(e.speed_min_rad_s, e.speed_max_rad_s);
    cmd - (pump + e.friction_torque_nm) / e.governor_gain_nm_s()
}

/// Pump flow reaching the motors over the flow they need: the steady
/// flow balance of the high line is `supplied = needed`.
fn flows(p: &PlantParams, dm: f64, s: &Steady) -> (f64, f64) {
    let dp = s.dp_pa.abs();
    let supplied = p.pump.volumetric_efficiency.eval(dp, s.stroke.abs())
        * s.stroke
        * p.pump.displacement_m3_per_rad
        * s.engine_rad_s;
    let eta_vm = p.motor.volumetric_efficiency.eval(dp, s.motor_rad_s.abs());
    (supplied, 4.0 * dm * s.motor_rad_s / eta_vm)
}

/// Steady state at a fixed stroke and governor setpoint on `grade_rad`.
pub fn steady_at_stroke(
    p: &PlantParams,
    stroke: f64,
    engine_cmd_rad_s: f64,
    grade_rad: f64,
    half_displacement: bool,
) -> Steady {
    let dm = p.motor.displacement_m3_per_rad * if half_displacement { 0.5 } else { 1.0 };
    let mut s = Steady {
        dp_pa: 0.0,
        motor_rad_s: 0.0,
        engine_rad_s: engine_cmd_rad_s,
        stroke,
    };
    for _ in 0..200 {
        let v = s.motor_rad_s * p.vehicle.wheel_radius_m;
        s.dp_pa = dp_for_torque(p, dm, load_torque_nm(p, v, grade_rad), s.motor_rad_s);
        s.engine_rad_s = engine_speed(p, engine_cmd_rad_s, stroke, s.dp_pa);
        let (supplied, needed) = flows(p, dm, &s);
        let next = if needed.abs() > 0.0 {
            s.motor_rad_s * supplied / needed
        } else {
            supplied / (4.0 * dm)
        };
        if (next - s.motor_rad_s).abs() < 1e-10 {
            s.motor_rad_s = next;
            break;
        }
        s.motor_rad_s = next;
    }
    s
}

/// Steady state at `speed_mps` with the governor at `engine_cmd_rad_s`:
/// the stroke that holds it.
pub fn steady_at_speed(
    p: &PlantParams,
    speed_mps: f64,
    engine_cmd_rad_s: f64,
    grade_rad: f64,
) -> Steady {
    let dm = p.motor.displacement_m3_per_rad;
    let n = speed_mps / p.vehicle.wheel_radius_m;
    let dp = dp_for_torque(p, dm, load_torque_nm(p, speed_mps, grade_rad), n);
    let mut s = Steady {
        dp_pa: dp,
        motor_rad_s: n,
        engine_rad_s: engine_cmd_rad_s,
        stroke: 0.5,
    };
    for _ in 0..200 {
        s.engine_rad_s = engine_speed(p, engine_cmd_rad_s, s.stroke, dp);
        let (supplied, needed) = flows(p, dm, &s);
        let next = s.stroke * needed / supplied;
        if (next - s.stroke).abs() < 1e-12 {
            s.stroke = next;
            break;
        }
        s.stroke = next;
    }
    s
}

/// The two-state plant `d/dt [Δp, ω] = A [Δp, ω] + b ε` about `s` on level
/// ground (engine speed held): `(a1, a0)` of its `s² + a1 s + a0`.
pub fn two_state(p: &PlantParams, s: &Steady) -> (f64, f64) {
    let dm = p.motor.displacement_m3_per_rad;
    let r = p.vehicle.wheel_radius_m;
    let c = p.circuit.line_capacitance_m3_pa();
    let j = p.vehicle.mass_kg * r * r + 4.0 * p.vehicle.wheel_inertia_kg_m2;
    let f = |dp: f64, w: f64| {
        let (supplied, needed) = flows(
            p,
            dm,
            &Steady {
                dp_pa: dp,
                motor_rad_s: w,
                ..*s
            },
        );
        (supplied - needed) / c
    };
    let g = |dp: f64, w: f64| {
        (4.0 * motor_eta_hm(p, dp, w) * dm * dp - 4.0 * load_torque_nm(p, w * r, 0.0)) / j
    };
    let (hp, hw) = (1e3, 1e-4);
    let (dp, w) = (s.dp_pa, s.motor_rad_s);
    let f_p = (f(dp + hp, w) - f(dp - hp, w)) / (2.0 * hp);
    let f_w = (f(dp, w + hw) - f(dp, w - hw)) / (2.0 * hw);
    let g_p = (g(dp + hp, w) - g(dp - hp, w)) / (2.0 * hp);
    let g_w = (g(dp, w + hw) - g(dp, w - hw)) / (2.0 * hw);
    (-(f_p + g_w), f_p * g_w - f_w * g_p)
}

/// The engine setpoint for `speed_mps`: the lowest governed speed at which
/// the stroke needed is at most `stroke_max` (the thesis's lowest-rpm rule).
pub fn engine_for_speed(p: &PlantParams, speed_mps: f64, stroke_max: f64) -> f64 {
    let (lo, hi) = (p.engine.speed_min_rad_s, p.engine.speed_max_rad_s);
    if steady_at_speed(p, speed_mps, lo, 0.0).stroke <= stroke_max {
        return lo;
    }
    let (mut a, mut b) = (lo, hi);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if steady_at_speed(p, speed_mps, m, 0.0).stroke > stroke_max {
            a = m;
        } else {
            b = m;
        }
    }
    b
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

/// The thesis's facts as targets: the pressures, top speeds and part-load
/// speed, and per gain region `(name, centre speed km/h, natural frequency
/// rad/s of the thesis's plant there)` ([`crate::thesis_plant::RecoveredPlant`]).
/// The ramp's 250 bar is read as the steady climb at 13 km/h, ± 10 %: fig. 35
/// rises from 20 to 250 bar over the 2 s of the entry, and the machine then
/// climbs at its setpoint.
pub fn thesis_targets(region: &[(String, f64, f64)]) -> Vec<Target> {
    let mut t = vec![
        Target {
            name: "Δp on level ground at 13 km/h [bar] (5.1, fig. 41: the minimum)".into(),
            quantity: Quantity::DpBar {
                speed_kmh: 13.0,
                grade_deg: 0.0,
            },
            value: 20.0,
            tolerance: 2.0,
        },
        Target {
            name: "Δp climbing the 10° ramp at 13 km/h, steady [bar] (fig. 35: 20 → 250 bar)"
                .into(),
            quantity: Quantity::DpBar {
                speed_kmh: 13.0,
                grade_deg: 10.0,
            },
            value: 250.0,
            tolerance: 25.0,
        },
        Target {
            name: "top speed, full stroke, 2200 rpm [km/h] (5.1)".into(),
            quantity: Quantity::SpeedKmh {
                stroke: 1.0,
                engine_rpm: 2200.0,
                half_displacement: false,
            },
            value: 25.0,
            tolerance: 1.0,
        },
        Target {
            name: "top speed, motors at half displacement [km/h] (5.1)".into(),
            quantity: Quantity::SpeedKmh {
                stroke: 1.0,
                engine_rpm: 2200.0,
                half_displacement: true,
            },
            value: 50.0,
            tolerance: 2.5,
        },
        Target {
            name: "speed at stroke 0.8, 1000 rpm [km/h] (4)".into(),
            quantity: Quantity::SpeedKmh {
                stroke: 0.8,
                engine_rpm: 1000.0,
                half_displacement: false,
            },
            value: 9.0,
            tolerance: 0.5,
        },
    ];
    for (name, speed_kmh, wn) in region {
        t.push(Target {
            name: format!(
                "natural frequency, {name} region at {speed_kmh:.1} km/h [rad/s] (3.3: the thesis's plant)"
            ),
            quantity: Quantity::NaturalFrequency {
                speed_kmh: *speed_kmh,
                stroke_max: 0.8,
            },
            value: *wn,
            tolerance: 0.05 * wn,
        });
    }
    t
}

/// The fits as one markdown table: each target, the thesis's value, the
/// plant `shipped`, and per fit its value and residual; then the parameters.
pub fn markdown(shipped: &PlantParams, fits: &[(&str, &Fit)]) -> String {
    let Some((_, first)) = fits.first() else {
        return String::new();
    };
    let mut s = String::from("| target | thesis (tolerance) | shipped |");
    let mut rule = String::from("| --- | --- | --- |");
    for (name, _) in fits {
        s.push_str(&format!(" {name} | residual |"));
        rule.push_str(" --- | --- |");
    }
    s.push('\n');
    s.push_str(&rule);
    s.push('\n');
    for (i, o) in first.outcomes.iter().enumerate() {
        s.push_str(&format!(
            "| {} | {} (± {}) | {:.2} |",
            o.target.name,
            fmt_g(o.target.value),
            fmt_g(o.target.tolerance),
            evaluate(shipped, &o.target.quantity)
        ));
        for (_, f) in fits {
            let o = &f.outcomes[i];
            let mark = if o.met() { "" } else { " (missed)" };
            s.push_str(&format!(" {:.2} | {:+.2}{mark} |", o.fitted, o.residual()));
        }
        s.push('\n');
    }
    let mut keys: Vec<Free> = Vec::new();
    for (_, f) in fits {
        for (k, _, _) in &f.parameters {
            if !keys.contains(k) {
                keys.push(*k);
            }
        }
    }
    for k in keys {
        s.push_str(&format!(
            "| `{}` (fitted) | – | {} |",
            k.key(),
            fmt_g(k.get(shipped))
        ));
        for (_, f) in fits {
            match f.parameters.iter().find(|(q, _, _)| *q == k) {
                Some((_, _, v)) => s.push_str(&format!(" **{}** | |", fmt_g(*v))),
                None => s.push_str(&format!(" {} (held) | |", fmt_g(k.get(&f.plant)))),
            }
        }
        s.push('\n');
    }
    let shipped_cost: f64 = first
        .outcomes
        .iter()
        .map(|o| {
            ((evaluate(shipped, &o.target.quantity) - o.target.value) / o.target.tolerance).powi(2)
        })
        .sum();
    s.push_str(&format!(
        "| weighted cost Σ(residual/tolerance)² | – | {shipped_cost:.2} |"
    ));
    for (_, f) in fits {
        s.push_str(&format!(" {:.2} | |", f.cost));
    }
    s.push('\n');
    s
}

/// Three significant figures, no trailing zeros beyond them.
fn fmt_g(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}
