//! The two line pressures, solved with the relief, charge and flushing
//! valves implicit.

pub(super) struct ValveFlows {
    /// Net relief flow A→B.
    pub(super) relief_a_to_b: f64,
    /// Charge (positive) or flushing (negative) flow into A.
    pub(super) charge_a: f64,
}

/// Solves the two line pressures with the valves implicit. The valves are
/// piecewise linear, so the solve guesses which are open, solves the 2×2
/// system and repeats until the guess holds (two or three passes at most).
pub(super) fn solve_pressures(
    c: &crate::params::CircuitParams,
    pa: f64,
    pb: f64,
    qa: f64,
    qb: f64,
    dt: f64,
) -> (f64, f64, ValveFlows) {
    let cap_dt = c.line_capacitance_m3_pa() / dt;
    let (gc, gr) = (c.charge_valve_gain_m3_s_pa, c.relief_gain_m3_s_pa);
    let (pc, pr) = (c.charge_pressure_pa, c.relief_pressure_pa);
    // The shuttle connects the lower line to the flushing valve: that line is
    // held at charge pressure both ways; the other has only its check valve.
    let a_low = pa < pb;
    let (mut ga, mut gb);
    let (mut na, mut nb) = (pa + qa / cap_dt, pb + qb / cap_dt);
    for _ in 0..4 {
        ga = if a_low || na < pc { gc } else { 0.0 };
        gb = if !a_low || nb < pc { gc } else { 0.0 };
        let rel = na - nb;
        let (g_rel, p_rel) = if rel > pr {
            (gr, pr)
        } else if rel < -pr {
            (gr, -pr)
        } else {
            (0.0, 0.0)
        };
        // Row A: (C/dt + ga + g_rel) pa' - g_rel pb' = C/dt pa + qa + ga pc + g_rel p_rel
        // Row B: -g_rel pa' + (C/dt + gb + g_rel) pb' = C/dt pb + qb + gb pc - g_rel p_rel
        let m11 = cap_dt + ga + g_rel;
        let m22 = cap_dt + gb + g_rel;
        let m12 = -g_rel;
        let r1 = cap_dt * pa + qa + ga * pc + g_rel * p_rel;
        let r2 = cap_dt * pb + qb + gb * pc - g_rel * p_rel;
        let inv_det = 1.0 / (m11 * m22 - m12 * m12);
        let sa = (r1 * m22 - m12 * r2) * inv_det;
        let sb = (m11 * r2 - m12 * r1) * inv_det;
        let same_guess = (ga > 0.0) == (a_low || sa < pc)
            && (gb > 0.0) == (!a_low || sb < pc)
            && (g_rel > 0.0) == ((sa - sb).abs() > pr);
        na = sa;
        nb = sb;
        if same_guess {
            break;
        }
    }
    let charge_a = if a_low || na < pc {
        gc * (pc - na)
    } else {
        0.0
    };
    let rel = na - nb;
    let relief_a_to_b = if rel > pr {
        gr * (rel - pr)
    } else if rel < -pr {
        gr * (rel + pr)
    } else {
        0.0
    };
    (
        na,
        nb,
        ValveFlows {
            relief_a_to_b,
            charge_a,
        },
    )
}
