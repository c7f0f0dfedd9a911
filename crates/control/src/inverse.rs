//! The steady-state model inverse: the stroke that holds a speed on a grade
//! at a given engine speed, from the plant's own efficiency tables. The
//! feed-forward uses the difference between the grade and level ground, so
//! it adds only what the pitch costs.

use wl_model::map::{Table2, TableRow};
use wl_model::units::GRAVITY_M_S2;
use wl_model::PlantParams;

/// The stroke ε at which the pump delivers `ratio` of its ideal full-stroke
/// flow against `dp_pa`: ε·η_vp(Δp, ε) = ratio, from Table 2 (`eta_vp`,
/// pressure × stroke); 0 for no flow, 1 when even full stroke falls short.
///
/// Solved exactly: at one pressure η_vp is linear in ε between the table's
/// stroke breakpoints, so ε·η_vp is a quadratic on each piece. Where a
/// table's efficiency falls with stroke fast enough to give more than one
/// such ε, the smallest (Table 2 as shipped gives one at every pressure).
/// A fixed-point iteration converges with a factor of about −0.6 at high
/// pressure (η_vp rises steeply with stroke) and is still 0.02 off after
/// six passes; the bisection this replaced took 21 lookups for 1e-6.
pub fn stroke_for_flow(eta_vp: &Table2, dp_pa: f64, ratio: f64) -> f64 {
    stroke_passing(eta_vp.row(dp_pa.abs()), Pass::Driving, ratio)
}

/// Which way the flow passes the pump, for [`stroke_passing`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum Pass {
    /// Driving: the pump delivers ε·η_vp of its ideal flow.
    Driving,
    /// Braking, the pump driven as a motor: it passes ε·(2 − η_vp).
    Braking,
}

impl Pass {
    /// The factor on ε in the flow passed: η_vp or 2 − η_vp.
    #[inline(always)]
    fn share(self, eta_vp: f64) -> f64 {
        match self {
            Pass::Driving => eta_vp,
            Pass::Braking => 2.0 - eta_vp,
        }
    }
}

/// The smallest stroke in [0, 1] at which the pump passes `ratio` of its
/// ideal full-stroke flow, `f(ε) = ε·share(η_vp(ε))` at one row of Table 2:
/// 0 for no flow (and NaN), 1 when even full stroke falls short
/// (`f(1) ≤ ratio`).
///
/// Exact, not iterated: at one pressure η_vp is linear in ε between the
/// table's stroke breakpoints (constant beyond them), so on each piece f
/// is a quadratic. The pieces are walked from ε = 0 up; the first that
/// reaches `ratio` at its end, or rises above it inside (a hump: only a
/// table whose efficiency falls with stroke has one), holds the answer,
/// the quadratic's root. Table 2 as shipped makes f rise with ε both
/// ways, so that is the one crossing there is; for a table that does not,
/// it is the first one.
fn stroke_passing(row: TableRow<'_>, pass: Pass, ratio: f64) -> f64 {
    if ratio.is_nan() || ratio <= 0.0 {
        return 0.0;
    }
    let s_full = pass.share(row.eval(1.0));
    if s_full <= ratio {
        return 1.0;
    }
    let (mut x0, mut s0) = (0.0, pass.share(row.eval(0.0)));
    for (k, &x1) in row.cols().iter().enumerate() {
        if x1 <= 0.0 {
            continue;
        }
        if x1 >= 1.0 {
            break;
        }
        let s1 = pass.share(row.at_col(k));
        if let Some(eps) = piece_crossing(x0, s0, x1, s1, ratio) {
            return eps;
        }
        (x0, s0) = (x1, s1);
    }
    // f(1) > ratio: the last piece reaches it.
    piece_crossing(x0, s0, 1.0, s_full, ratio).unwrap_or(1.0)
}

/// The smallest ε in [x0, x1] with `ε·s(ε) = r`, `s` linear from `s0` at
/// `x0` to `s1` at `x1`, given `x0·s0 < r`; `None` when the product stays
/// below `r` on the piece.
#[inline(always)]
fn piece_crossing(x0: f64, s0: f64, x1: f64, s1: f64, r: f64) -> Option<f64> {
    let len = x1 - x0;
    let k = (s1 - s0) / len;
    // From the piece's start: f(x0 + t) = f(x0) + b t + k t², b = f'(x0).
    let b = s0 + k * x0;
    let d = r - x0 * s0;
    let disc = b * b + 4.0 * k * d;
    if x1 * s1 < r {
        // Below r at both ends: above it in between only over a hump (k < 0
        // and f falling at x1), at its smaller root.
        if k >= 0.0 || b + 2.0 * k * len >= 0.0 || b <= 0.0 || disc < 0.0 {
            return None;
        }
        let t = 2.0 * d / (b + disc.sqrt());
        return (t <= len).then_some(x0 + t);
    }
    // k t² + b t − d = 0, d > 0: its smallest positive root, in the form
    // that does not cancel (k → 0 gives d / b). The root is in the piece;
    // rounding may put it a hair outside, or (f flat at a tangency) lose it.
    let t = if b > 0.0 {
        2.0 * d / (b + disc.max(0.0).sqrt())
    } else if k > 0.0 {
        (disc.sqrt() - b) / (2.0 * k)
    } else {
        len
    };
    Some((x0 + t).clamp(x0, x1))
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
        let driving = stroke_passing(d.eta_vp, Pass::Driving, d.driving_m3_s / ideal_per_stroke);
        if d.w_brake == 0.0 {
            return driving;
        }
        // The pump driven as a motor passes `ε D_p ω_e (2 − η_vp(Δp, ε))`.
        // Blended with the driving stroke over the first 20 bar, so nothing
        // steps where the load crosses zero.
        let ratio = d.braking_m3_s / ideal_per_stroke;
        let braking = stroke_passing(d.eta_vp, Pass::Braking, ratio);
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

#[cfg(test)]
mod tests {
    use super::*;

    const BAR: f64 = 1e5;

    /// Thesis Table 2 as config/iha_machine.yaml ships it, in the units the
    /// parameter loader makes of it (Pa; stroke percent × 0.01).
    fn table2() -> Table2 {
        Table2::new(
            [20.0, 100.0, 200.0, 300.0, 400.0].map(|p| p * BAR).to_vec(),
            [0.0, 30.0, 60.0, 100.0].map(|s| s * 0.01).to_vec(),
            vec![
                vec![0.40, 0.9000, 0.9500, 0.9700],
                vec![0.30, 0.5868, 0.7581, 0.8661],
                vec![0.20, 0.3658, 0.6422, 0.8007],
                vec![0.10, 0.1689, 0.5001, 0.7304],
                vec![0.05, 0.0901, 0.4500, 0.6401],
            ],
        )
        .unwrap()
    }

    /// A table whose two rows are both `values` over `cols`.
    fn one_row(cols: &[f64], values: &[f64]) -> Table2 {
        Table2::new(
            vec![0.0, 400.0 * BAR],
            cols.to_vec(),
            vec![values.to_vec(), values.to_vec()],
        )
        .unwrap()
    }

    /// The flow passed at `eps`, read from the table as the plant reads it.
    fn passed(row: TableRow<'_>, pass: Pass, eps: f64) -> f64 {
        eps * pass.share(row.eval(eps))
    }

    /// The first stroke at which [`passed`] reaches `ratio`, the slow way:
    /// a scan in 4000 steps for the first step that reaches it, then 50
    /// halvings of that step (the same edge cases as [`stroke_passing`]).
    fn reference(row: TableRow<'_>, pass: Pass, ratio: f64) -> f64 {
        if ratio.is_nan() || ratio <= 0.0 {
            return 0.0;
        }
        if passed(row, pass, 1.0) <= ratio {
            return 1.0;
        }
        let n = 4_000;
        let k = (1..=n)
            .find(|&k| passed(row, pass, f64::from(k) / f64::from(n)) >= ratio)
            .expect("f(1) > ratio");
        let (mut a, mut b) = (f64::from(k - 1) / f64::from(n), f64::from(k) / f64::from(n));
        for _ in 0..50 {
            let mid = 0.5 * (a + b);
            if passed(row, pass, mid) < ratio {
                a = mid;
            } else {
                b = mid;
            }
        }
        0.5 * (a + b)
    }

    /// The ratios worth asking at one row: none, tiny, each breakpoint's
    /// flow exactly and a hair either side, a grid, near and at full
    /// stroke's flow, and above it.
    fn ratios(row: TableRow<'_>, pass: Pass) -> Vec<f64> {
        let full = passed(row, pass, 1.0);
        let mut r = vec![0.0, -0.1, f64::NAN, f64::NEG_INFINITY, 1e-300, 1e-12, 1e-6];
        for &c in row.cols().iter().filter(|&&c| c > 0.0 && c < 1.0) {
            let at = passed(row, pass, c);
            r.extend([at, at.next_down(), at.next_up(), at * (1.0 - 1e-9)]);
        }
        r.extend((1..200).map(|k| full * f64::from(k) / 200.0));
        r.extend([full * (1.0 - 1e-12), full.next_down(), full, full.next_up()]);
        r.extend([1.0, 2.0, 3.0, f64::INFINITY]);
        r
    }

    /// Pressures below the first row, on and between rows, above the last,
    /// zero, negative (its magnitude is used) and NaN (the first row).
    fn pressures() -> Vec<f64> {
        let mut p: Vec<f64> = [0.0, 5.0, 20.0, 55.0, 100.0, 150.0, 200.0, 250.0, 299.9]
            .into_iter()
            .chain([300.0, 350.0, 400.0, 450.0, 1000.0, -150.0, -400.0, -1e4])
            .map(|b| b * BAR)
            .collect();
        p.push(f64::NAN);
        p
    }

    fn assert_agrees(t: &Table2, dp: f64, pass: Pass, ratio: f64) {
        let row = t.row(dp.abs());
        // Driving through the public entry, which takes |Δp| itself.
        let exact = match pass {
            Pass::Driving => stroke_for_flow(t, dp, ratio),
            Pass::Braking => stroke_passing(row, pass, ratio),
        };
        let slow = reference(row, pass, ratio);
        assert!(
            (exact - slow).abs() <= 1e-9,
            "{pass:?} at {dp} Pa, ratio {ratio}: {exact} vs {slow}"
        );
    }

    /// Table 2 as shipped: the exact inverse equals the dense reference
    /// driving and braking, over pressures and ratios (the edges too).
    #[test]
    fn exact_inverse_agrees_with_a_dense_reference_on_table_2() {
        let t = table2();
        for dp in pressures() {
            for pass in [Pass::Driving, Pass::Braking] {
                for ratio in ratios(t.row(dp.abs()), pass) {
                    assert_agrees(&t, dp, pass, ratio);
                }
            }
        }
    }

    /// Stroke → flow → stroke comes back, on the breakpoints and between,
    /// both ways (full stroke's own flow is "full stroke falls short": 1).
    #[test]
    fn stroke_to_flow_and_back() {
        let t = table2();
        let mut strokes: Vec<f64> = (0..=1000).map(|k| f64::from(k) / 1000.0).collect();
        strokes.extend([1e-9, 0.3 - 1e-12, 0.3 + 1e-12, 0.6 - 1e-12, 1.0 - 1e-9]);
        for dp in pressures() {
            let row = t.row(dp.abs());
            for pass in [Pass::Driving, Pass::Braking] {
                for &eps in &strokes {
                    let back = stroke_passing(row, pass, passed(row, pass, eps));
                    assert!(
                        (back - eps).abs() <= 1e-9,
                        "{pass:?} at {dp} Pa: {eps} -> {back}"
                    );
                }
            }
        }
    }

    /// The edge behaviour the callers rely on.
    #[test]
    fn no_flow_is_zero_stroke_and_too_much_is_full() {
        let t = table2();
        for pass in [Pass::Driving, Pass::Braking] {
            let row = t.row(250.0 * BAR);
            for r in [0.0, -1.0, f64::NAN, f64::NEG_INFINITY] {
                assert_eq!(stroke_passing(row, pass, r), 0.0, "{pass:?} {r}");
            }
            let full = passed(row, pass, 1.0);
            for r in [full, full + 1e-3, f64::INFINITY] {
                assert_eq!(stroke_passing(row, pass, r), 1.0, "{pass:?} {r}");
            }
            assert!(stroke_passing(row, pass, full.next_down()) < 1.0);
        }
    }

    /// The assumption under "the one crossing there is": on Table 2 as
    /// shipped the flow passed rises with stroke at every pressure, both
    /// ways (so the first crossing is the bisection's).
    #[test]
    fn table_2_passes_more_with_more_stroke() {
        let t = table2();
        for dp in (0..=45).map(|k| f64::from(k) * 10.0 * BAR) {
            let row = t.row(dp);
            for pass in [Pass::Driving, Pass::Braking] {
                let f: Vec<f64> = (0..=1000)
                    .map(|k| passed(row, pass, f64::from(k) / 1000.0))
                    .collect();
                assert!(f.windows(2).all(|w| w[1] > w[0]), "{pass:?} at {dp} Pa");
            }
        }
    }

    /// Tables a user could write: efficiency falling with stroke (the flow
    /// passed has a hump inside a piece, both ways), breakpoints that do
    /// not start at 0 or end at 1, a flat stretch of no flow, a negative
    /// entry, two columns only. The answer is the first stroke that passes
    /// the flow (a bisection over [0, 1] would find a later crossing over
    /// the first two humps), and the reference agrees everywhere.
    #[test]
    fn odd_tables_give_the_first_crossing() {
        let tables = [
            // Driving: f rises to 0.4 at 0.4, a hump to 0.4011 in (0.4, 0.8),
            // down to 0.08, up to 1 at full stroke.
            one_row(&[0.0, 0.4, 0.8, 1.0], &[1.0, 1.0, 0.1, 1.0]),
            // Braking: 2 − η falls from 2 to 0.1 over [0, 0.5]: a hump to
            // 0.263, then it rises to 2.
            one_row(&[0.0, 0.5, 1.0], &[0.0, 1.9, 0.0]),
            one_row(&[0.2, 0.5, 1.5], &[0.5, 0.7, 0.9]),
            one_row(&[-0.5, 0.25, 2.0], &[0.9, 0.3, 1.2]),
            one_row(&[0.0, 0.3, 0.6, 1.0], &[0.0, 0.0, 0.5, 0.8]),
            one_row(&[0.0, 1.0], &[-0.5, 1.0]),
            one_row(&[0.0, 1.0], &[0.9, 0.9]),
        ];
        for t in &tables {
            for pass in [Pass::Driving, Pass::Braking] {
                for ratio in ratios(t.row(0.0), pass) {
                    assert_agrees(t, 0.0, pass, ratio);
                }
            }
        }
        // The humps themselves, where a bisection goes wrong.
        let row = tables[0].row(0.0);
        let eps = stroke_passing(row, Pass::Driving, 0.4005);
        assert!(eps > 0.4 && eps < 0.43, "{eps}");
        assert!((passed(row, Pass::Driving, eps) - 0.4005).abs() < 1e-12);
        let row = tables[1].row(0.0);
        let eps = stroke_passing(row, Pass::Braking, 0.2);
        // 3.8 ε² − 2 ε + 0.2 = 0, the smaller root.
        assert!((eps - (2.0 - 0.96f64.sqrt()) / 7.6).abs() < 1e-12, "{eps}");
    }
}
