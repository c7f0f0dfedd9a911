//! The steady-state model inverse: the stroke that holds a speed on a grade
//! at a given engine speed, from the plant's own efficiency tables. The
//! feed-forward uses the difference between the grade and level ground, so
//! it adds only what the pitch costs.

use wl_model::units::GRAVITY_M_S2;
use wl_model::PlantParams;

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

    /// Differential pressure that holds speed `v_mps` on `pitch_rad`.
    pub fn load_pressure_pa(&self, v_mps: f64, pitch_rad: f64) -> f64 {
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
    pub fn steady_stroke(&self, v_mps: f64, engine_rad_s: f64, pitch_rad: f64) -> f64 {
        let p = &self.plant;
        let r = p.vehicle.wheel_radius_m;
        let w = v_mps.max(0.0) / r;
        let dp = self.load_pressure_pa(v_mps, pitch_rad).abs();
        let q =
            4.0 * p.motor.displacement_m3_per_rad * w / p.motor.volumetric_efficiency.eval(dp, w);
        let ideal_per_stroke = p.pump.displacement_m3_per_rad * engine_rad_s.max(1.0);
        // ε = Q/(D_p ω_e η_vp(ε, Δp)); η_vp rises with ε, so iterate from ε = Q/(D_p ω_e).
        let mut eps = (q / ideal_per_stroke).min(1.0);
        for _ in 0..6 {
            let eta = p.pump.volumetric_efficiency.eval(dp, eps).max(0.05);
            eps = (q / (ideal_per_stroke * eta)).min(1.0);
        }
        eps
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
