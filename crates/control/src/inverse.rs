//! The steady-state model inverse: the stroke that holds a speed on a grade
//! at a given engine speed, from the plant's own efficiency tables. The
//! feed-forward uses the difference between the grade and level ground, so
//! it adds only what the pitch costs.

use wl_model::map::{Table2, TableRow};
use wl_model::units::GRAVITY_M_S2;
use wl_model::PlantParams;

/// The stroke ε at which the pump delivers `ratio` of its ideal full-stroke
/// flow against `dp_pa`: ε·η_vp(Δp, ε) = ratio, from Table 2 (`eta_vp`,
/// pressure × stroke); 1 when even full stroke falls short.
///
/// Both factors rise with ε, so bisection on [0, 1] (20 halvings: 1e-6). A
/// fixed-point iteration converges with a factor of about −0.6 at high
/// pressure (η_vp rises steeply with stroke) and is still 0.02 off after
/// six passes.
pub fn stroke_for_flow(eta_vp: &Table2, dp_pa: f64, ratio: f64) -> f64 {
    // One pressure throughout: the table's row is found once.
    let at_dp = eta_vp.row(dp_pa.abs());
    stroke_passing(|eps| eps * at_dp.eval(eps), ratio)
}

/// The stroke in [0, 1] at which `passed` (rising with the stroke) reaches
/// `ratio`: 0 for no flow, 1 when even full stroke falls short, else by
/// bisection (20 halvings: 1e-6).
fn stroke_passing(passed: impl Fn(f64) -> f64, ratio: f64) -> f64 {
    if ratio.is_nan() || ratio <= 0.0 {
        return 0.0;
    }
    if passed(1.0) <= ratio {
        return 1.0;
    }
    let (mut a, mut b) = (0.0, 1.0);
    for _ in 0..20 {
        let mid = 0.5 * (a + b);
        if passed(mid) < ratio {
            a = mid;
        } else {
            b = mid;
        }
    }
    0.5 * (a + b)
}

/// What [`SteadyInverse::steady_stroke`] needs from the speed and the load,
/// apart from the engine speed: Table 2 at the load, and the pump flows
/// that hold the speed driving and braking.
struct Demand<'a> {
    eta_vp: TableRow<'a>,
    driving_m3_s: f64,
    braking_m3_s: f64,
    w_brake: f64,
}

/// Steady-state inverse of the drive (Tables 1-3, rolling resistance, grade).
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyInverse {
    plant: PlantParams,
}

impl SteadyInverse {
    /// Uses the plant's parameters as the controller's model of the machine.
    pub fn new(plant: &PlantParams) -> Self {
        Self {
            plant: plant.clone(),
        }
    }

    /// The machine it models.
    pub fn plant(&self) -> &PlantParams {
        &self.plant
    }

    /// Lowest engine speed *command* at which the steady state holds `v_mps`
    /// on `pitch_rad` with at most `stroke_max` and a pump torque within
    /// `reserve` of the full-load torque; the governor's droop at that load
    /// is added. The governed maximum when nothing suffices.
    pub fn engine_speed_for(
        &self,
        v_mps: f64,
        pitch_rad: f64,
        stroke_max: f64,
        reserve: f64,
    ) -> f64 {
        if v_mps < 0.0 {
            // Backwards the machine is the mirror image: the same engine.
            return self.engine_speed_for(-v_mps, -pitch_rad, stroke_max, reserve);
        }
        let e = &self.plant.engine;
        // Only the pump's ideal flow depends on the engine speed: the load
        // and the flows it asks for are found once for the whole bisection.
        let load = self.load_pressure_pa(v_mps, pitch_rad);
        let demand = self.demand(v_mps, load);
        let dp = load.max(0.0);
        let per_stroke = self.plant.pump.displacement_m3_per_rad * dp
            / self.plant.pump.hydromechanical_efficiency;
        let torque = |w: f64| self.stroke_for(&demand, w) * per_stroke;
        let ok = |w: f64| {
            // One inverse for both limits (the torque is the stroke's).
            let stroke = self.stroke_for(&demand, w);
            stroke <= stroke_max && stroke * per_stroke <= reserve * e.torque_curve_nm.eval(w)
        };
        let (lo, hi) = (e.speed_min_rad_s, e.speed_max_rad_s);
        let w = if ok(lo) {
            lo
        } else if !ok(hi) {
            hi
        } else {
            // 12 halvings of the 1200 rpm range: 0.3 rpm.
            let (mut a, mut b) = (lo, hi);
            for _ in 0..12 {
                let mid = 0.5 * (a + b);
                if ok(mid) {
                    b = mid;
                } else {
                    a = mid;
                }
            }
            b
        };
        let load = torque(w) + e.friction_torque_nm;
        (w + load / e.governor_gain_nm_s()).min(hi)
    }

    /// Mean wheel speed over ground speed, `mean(1 + slip)`, when the tires
    /// carry the grade force on `pitch_rad` at surface friction `friction`
    /// (steady state: equal motor torques, the axle loads shifted by the
    /// grade, the tire curve inverted). 1 for the simplified model, which
    /// has no slip. The encoders see wheel speed; this turns it into speed
    /// over ground.
    pub fn slip_factor(&self, pitch_rad: f64, friction: f64) -> f64 {
        let p = &self.plant;
        if p.model == wl_model::VehicleModel::Simplified || !pitch_rad.is_finite() {
            return 1.0;
        }
        let v = &p.vehicle;
        let t = &v.tire;
        let mg = v.mass_kg * GRAVITY_M_S2;
        let (sin, cos) = pitch_rad.sin_cos();
        let along = mg * sin;
        let wheelbase = v.cog_to_front_axle_m + v.cog_to_rear_axle_m;
        let front = 0.5 * (mg * cos * v.cog_to_rear_axle_m - along * v.cog_height_m) / wheelbase;
        let rear = 0.5 * (mg * cos * v.cog_to_front_axle_m + along * v.cog_height_m) / wheelbase;
        let force = along / 4.0;
        let slip = |fz: f64| {
            let peak = fz * friction * t.d;
            if peak <= 0.0 {
                return 0.0;
            }
            // F = peak sin(C atan(B s)), below the peak (the working branch).
            let f = (force / peak).clamp(-0.999, 0.999);
            (f.asin() / t.c).tan() / t.b
        };
        1.0 + 0.5 * (slip(front) + slip(rear))
    }

    /// Differential pressure that holds speed `v_mps` on `pitch_rad`
    /// (backwards: the mirror image, line B high on an uphill).
    pub fn load_pressure_pa(&self, v_mps: f64, pitch_rad: f64) -> f64 {
        if v_mps < 0.0 {
            return -self.load_pressure_pa(-v_mps, -pitch_rad);
        }
        let p = &self.plant;
        let v = &p.vehicle;
        let force =
            v.mass_kg * GRAVITY_M_S2 * (pitch_rad.sin() + v.rolling_resistance * pitch_rad.cos());
        let torque = force * v.wheel_radius_m / 4.0;
        let n = (v_mps / v.wheel_radius_m).abs();
        let d = p.motor.displacement_m3_per_rad;
        // Δp = T/(D η_hm(n, Δp)): three fixed-point passes converge to < 0.1 bar
        // because η_hm changes by under 0.1 per 100 bar.
        let mut dp = torque / (d * 0.9);
        for _ in 0..3 {
            let eta = p.motor.hydromechanical_efficiency.eval(dp.abs(), n);
            dp = torque / (d * eta);
        }
        dp
    }

    /// Stroke that holds `v_mps` on `pitch_rad` with the engine at `w_e`.
    /// Backwards it is the mirror image, `−ε(−v, −θ)`: a grade that is
    /// uphill forwards is downhill in reverse (REP 103: pitch is the
    /// machine's, uphill positive when facing up the slope).
    pub fn steady_stroke(&self, v_mps: f64, engine_rad_s: f64, pitch_rad: f64) -> f64 {
        if v_mps < 0.0 {
            return -self.steady_stroke(-v_mps, engine_rad_s, -pitch_rad);
        }
        let load = self.load_pressure_pa(v_mps, pitch_rad);
        self.stroke_for(&self.demand(v_mps, load), engine_rad_s)
    }

    /// The flows the motors ask for at `v_mps` (not negative) against
    /// `load_pa`, which do not depend on the engine speed
    /// ([`Self::engine_speed_for`] tries many engine speeds at one load).
    fn demand(&self, v_mps: f64, load_pa: f64) -> Demand<'_> {
        let p = &self.plant;
        let r = p.vehicle.wheel_radius_m;
        let w = if v_mps.is_finite() { v_mps } else { 0.0 } / r;
        let dp = load_pa.abs();
        let eta_m = p.motor.volumetric_efficiency.eval(dp, w);
        let d_m = p.motor.displacement_m3_per_rad;
        Demand {
            eta_vp: p.pump.volumetric_efficiency.row(dp),
            driving_m3_s: 4.0 * d_m * w / eta_m,
            // Braking (a descent): the leakage leaves the line the motors
            // fill, as the plant has it: the motors deliver
            // `D_m ω (2 − 1/η_vm)`.
            braking_m3_s: 4.0 * d_m * w * (2.0 - 1.0 / eta_m),
            w_brake: crate::optimizer::braking_weight(load_pa),
        }
    }

    /// [`Self::steady_stroke`] for a [`Demand`], with the engine at `engine_rad_s`.
    fn stroke_for(&self, d: &Demand<'_>, engine_rad_s: f64) -> f64 {
        let ideal_per_stroke = self.plant.pump.displacement_m3_per_rad * engine_rad_s.max(1.0);
        let driving = stroke_passing(
            |eps| eps * d.eta_vp.eval(eps),
            d.driving_m3_s / ideal_per_stroke,
        );
        if d.w_brake == 0.0 {
            return driving;
        }
        // The pump driven as a motor passes `ε D_p ω_e (2 − η_vp(Δp, ε))`,
        // which rises with ε: bisection. Blended with the driving stroke
        // over the first 20 bar, so nothing steps where the load crosses
        // zero.
        let ratio = d.braking_m3_s / ideal_per_stroke;
        let braking = stroke_passing(|e| e * (2.0 - d.eta_vp.eval(e)), ratio);
        driving + d.w_brake * (braking - driving)
    }

    /// Extra stroke the grade needs over level ground at this operating point.
    pub fn pitch_stroke(&self, v_mps: f64, engine_rad_s: f64, pitch_rad: f64) -> f64 {
        if !(v_mps.is_finite() && engine_rad_s.is_finite() && pitch_rad.is_finite()) {
            return 0.0;
        }
        self.steady_stroke(v_mps, engine_rad_s, pitch_rad)
            - self.steady_stroke(v_mps, engine_rad_s, 0.0)
    }
}
