//! The analysis as markdown tables, one row per gain region.

use super::RegionResult;
use std::path::Path;
use wl_analysis::linear::StepMetrics;

pub(super) fn display(p: &Path) -> String {
    p.display().to_string()
}

pub(super) fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("–".into(), |v| format!("{v:.1}{unit}"))
}

pub(super) fn step_cell(m: &StepMetrics) -> String {
    format!(
        "{:.2} % / {:.3} s",
        m.overshoot_percent, m.settling_time_2pct_s
    )
}

pub(super) fn markdown(rs: &[RegionResult]) -> String {
    let mut s = String::from(
        "(a) The thesis's plant G(s) = k/(s² + a1 s + a0), recovered from its closed-loop poles with Table 4 as a parallel PID on km/h:\n\n\
         | region | C(s) zeros: here / thesis (max distance) | G(s): k, a1, a0 (consistency) | DC gain, ωn, ζ | closed-loop poles (recovered) | step: recovered plant | step: published poles | step: thesis | step: implemented discrete PID |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for r in rs {
        let tp = &r.thesis_plant;
        let thesis = r
            .thesis_step
            .map_or("–".into(), |(o, t)| format!("{o} % / {t} s"));
        s.push_str(&format!(
            "| {} | {} / {} ({:.1e}) | {:.2}, {:.4}, {:.4} ({:.1e}) | {:.2} km/h per stroke, {:.3} rad/s, {:.3} | {} | {} | {} | {} | {} |\n",
            r.region,
            r.controller_zeros.join(", "),
            r.thesis_zeros.join(", "),
            r.zeros_max_error,
            tp.k,
            tp.a1,
            tp.a0,
            tp.consistency,
            tp.dc_gain_kmh_per_stroke,
            tp.natural_frequency_rad_s,
            tp.damping_ratio,
            tp.closed_loop_poles.join(", "),
            step_cell(&tp.step),
            step_cell(&tp.step_of_published_poles),
            thesis,
            step_cell(&tp.implemented_step),
        ));
    }
    s.push_str(
        "\n(b) This project's plant, linearised at the region's centre speed, with the implemented discrete PID:\n\n\
         | region | point | gain margin | phase margin (at) | overshoot: here / thesis | 2 % settling: here / thesis | dominant closed-loop poles: here / thesis | model-inverse FF |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for r in rs {
        let (tos, tst) = r.thesis_step.map_or(("–".into(), "–".into()), |(o, t)| {
            (format!("{o} %"), format!("{t} s"))
        });
        let here: Vec<&str> = r
            .closed_loop_poles
            .iter()
            .take(2)
            .map(String::as_str)
            .collect();
        let thesis: Vec<&str> = r
            .thesis_poles
            .iter()
            .rev()
            .take(2)
            .map(String::as_str)
            .collect();
        s.push_str(&format!(
            "| {} | {:.1} km/h, {:.0} rpm, stroke {:.2}, {:.0} bar | {} | {} ({}) | {:.1} % / {} | {:.2} s / {} | {} / {} | {:.4}/deg |\n",
            r.region,
            r.speed_kmh,
            r.engine_rpm,
            r.stroke,
            r.dp_bar,
            opt(r.margins.gain_margin_db, " dB"),
            opt(r.margins.phase_margin_deg, "°"),
            opt(r.margins.gain_crossover_rad_s, " rad/s"),
            r.step.overshoot_percent,
            tos,
            r.step.settling_time_2pct_s,
            tst,
            here.join(", "),
            thesis.join(", "),
            r.ff_stroke_per_deg,
        ));
    }
    s
}
