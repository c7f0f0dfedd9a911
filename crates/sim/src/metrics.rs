//! The summary of a run: steady speeds, step metrics, terrain traverse,
//! pressures, engine range, saturation and energy.

use crate::runner::{Sample, Trace};
use crate::scenario::Scenario;
use serde::Serialize;
use wl_model::units::{mps_to_kmh, pa_to_bar, rad_s_to_rpm, rad_to_deg};

/// A stretch of constant setpoint and commands.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Phase {
    /// Start time.
    pub start_s: f64,
    /// End time.
    pub end_s: f64,
    /// Setpoint in force.
    pub setpoint_kmh: f64,
    /// Fixed engine command, when the scenario gives one.
    pub engine_rpm_cmd: Option<f64>,
    /// Fixed stroke command, when the scenario gives one.
    pub stroke_percent_cmd: Option<f64>,
    /// Start of the window over which "steady" values are taken (the last
    /// 30 % of the phase, at most 5 s).
    pub steady_from_s: f64,
    /// Mean speed in the steady window.
    pub steady_speed_kmh: f64,
    /// Mean engine speed in the steady window.
    pub steady_engine_rpm: f64,
    /// Mean differential pressure in the steady window.
    pub steady_dp_bar: f64,
    /// Peak-to-peak differential pressure in the steady window: the
    /// amplitude of a pressure oscillation (Appendix C), ~0 when steady.
    pub steady_dp_ripple_bar: f64,
    /// Mean |setpoint − speed| in the steady window.
    pub mean_abs_error_kmh: f64,
    /// Largest |setpoint − speed| in the steady window.
    pub max_abs_error_kmh: f64,
}

/// Response to one setpoint step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepMetric {
    /// When the setpoint changed.
    pub t_s: f64,
    /// Setpoint before.
    pub from_kmh: f64,
    /// Setpoint after.
    pub to_kmh: f64,
    /// Peak beyond the new setpoint, percent of the step size.
    pub overshoot_percent: f64,
    /// Time after the step until the speed stays within 2 % of the step size
    /// of the new setpoint, or `None` if it does not settle before the next change.
    pub settling_time_2pct_s: Option<f64>,
}

/// How the machine crossed one terrain segment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentMetric {
    /// Segment name.
    pub name: String,
    /// Grade.
    pub slope_deg: f64,
    /// Length.
    pub length_m: f64,
    /// When the CoG reached the segment start.
    pub entry_s: Option<f64>,
    /// When the CoG reached the segment end.
    pub exit_s: Option<f64>,
    /// `exit_s − entry_s`.
    pub traverse_s: Option<f64>,
    /// Lowest speed while on the segment.
    pub min_speed_kmh: Option<f64>,
    /// Mean |setpoint − speed| while on the segment.
    pub mean_abs_error_kmh: Option<f64>,
    /// Largest |setpoint − speed| while on the segment.
    pub max_abs_error_kmh: Option<f64>,
    /// Highest differential pressure while on the segment.
    pub max_dp_bar: Option<f64>,
    /// Largest speed above the setpoint in the 20 s after the exit, percent
    /// of the setpoint (the wind-up overshoot after a climb).
    pub exit_overshoot_percent: Option<f64>,
}

/// Everything `summary.json` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Drive mode.
    pub mode: String,
    /// Vehicle model.
    pub model: String,
    /// Simulated duration.
    pub duration_s: f64,
    /// Time of the last recorded sample.
    pub recorded_s: f64,
    /// The trace stops short of the duration (a run stopped early, e.g.
    /// the launcher interrupted by Ctrl-C): the figures cover what ran.
    pub partial: bool,
    /// Plant step.
    pub step_s: f64,
    /// Control period.
    pub control_period_s: f64,
    /// Phases of constant setpoint/commands.
    pub phases: Vec<Phase>,
    /// Setpoint steps.
    pub steps: Vec<StepMetric>,
    /// Terrain segments.
    pub segments: Vec<SegmentMetric>,
    /// Highest differential pressure.
    pub peak_dp_bar: f64,
    /// When it occurred.
    pub peak_dp_t_s: f64,
    /// Lowest engine speed.
    pub engine_rpm_min: f64,
    /// Highest engine speed.
    pub engine_rpm_max: f64,
    /// Time the stroke command sat at ±100 %.
    pub stroke_saturated_s: f64,
    /// Time any relief valve was open.
    pub relief_open_s: f64,
    /// Energy the engine delivered.
    pub engine_energy_mj: f64,
    /// Energy burnt in the relief valves.
    pub relief_energy_kj: f64,
    /// Fuel burnt (engine BSFC map, `machine.engine.bsfc`).
    pub fuel_g: f64,
    /// Distance travelled.
    pub distance_m: f64,
    /// Speed at the end.
    pub final_speed_kmh: f64,
    /// The engine stalled.
    pub engine_stalled: bool,
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

fn err_kmh(s: &Sample) -> f64 {
    mps_to_kmh((s.setpoint_mps - s.state.speed_mps).abs())
}

/// Computes the summary of `trace` for `scn`.
pub fn summarize(scn: &Scenario, trace: &Trace, mode: &str, model: &str) -> Summary {
    let ss = &trace.samples;
    let t_of = |s: &Sample| s.state.t_s;
    let mut cuts: Vec<f64> = scn.setpoint_mps.change_times().collect();
    if let Some(c) = &scn.commands {
        cuts.extend(c.engine_speed_rad_s.change_times());
        cuts.extend(c.stroke.change_times());
    }
    cuts.push(0.0);
    cuts.push(scn.duration_s);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();

    let mut phases = Vec::new();
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let from = b - (0.3 * (b - a)).min(5.0);
        let win: Vec<&Sample> = ss
            .iter()
            .filter(|s| t_of(s) > from && t_of(s) <= b)
            .collect();
        if win.is_empty() {
            continue;
        }
        phases.push(Phase {
            start_s: a,
            end_s: b,
            setpoint_kmh: mps_to_kmh(scn.setpoint_mps.at(a)),
            engine_rpm_cmd: scn
                .commands
                .as_ref()
                .map(|c| rad_s_to_rpm(c.engine_speed_rad_s.at(a))),
            stroke_percent_cmd: scn.commands.as_ref().map(|c| 100.0 * c.stroke.at(a)),
            steady_from_s: from,
            steady_speed_kmh: mps_to_kmh(mean(win.iter().map(|s| s.state.speed_mps))),
            steady_engine_rpm: rad_s_to_rpm(mean(win.iter().map(|s| s.state.engine_speed_rad_s))),
            steady_dp_bar: pa_to_bar(mean(win.iter().map(|s| s.state.dp_pa()))),
            steady_dp_ripple_bar: pa_to_bar(
                win.iter()
                    .map(|s| s.state.dp_pa())
                    .fold(f64::NEG_INFINITY, f64::max)
                    - win
                        .iter()
                        .map(|s| s.state.dp_pa())
                        .fold(f64::INFINITY, f64::min),
            ),
            mean_abs_error_kmh: mean(win.iter().map(|s| err_kmh(s))),
            max_abs_error_kmh: win.iter().map(|s| err_kmh(s)).fold(0.0, f64::max),
        });
    }

    let mut steps = Vec::new();
    let changes: Vec<f64> = scn.setpoint_mps.change_times().collect();
    for (i, &t0) in changes.iter().enumerate() {
        let t1 = changes.get(i + 1).copied().unwrap_or(scn.duration_s);
        let from = scn.setpoint_mps.at(t0 - 1e-9);
        let to = scn.setpoint_mps.at(t0);
        let size = to - from;
        let win: Vec<&Sample> = ss
            .iter()
            .filter(|s| t_of(s) > t0 && t_of(s) <= t1)
            .collect();
        if win.is_empty() || size == 0.0 {
            continue;
        }
        let beyond = win
            .iter()
            .map(|s| (s.state.speed_mps - to) * size.signum())
            .fold(0.0, f64::max);
        let band = 0.02 * size.abs();
        let last_out = win
            .iter()
            .rposition(|s| (s.state.speed_mps - to).abs() > band);
        let settling = match last_out {
            None => Some(0.0),
            Some(k) if k + 1 < win.len() => Some(t_of(win[k + 1]) - t0),
            Some(_) => None,
        };
        steps.push(StepMetric {
            t_s: t0,
            from_kmh: mps_to_kmh(from),
            to_kmh: mps_to_kmh(to),
            overshoot_percent: 100.0 * beyond / size.abs(),
            settling_time_2pct_s: settling,
        });
    }

    let crossing = |pos: f64| ss.iter().find(|s| s.state.distance_m >= pos).map(t_of);
    let segments = scn
        .terrain
        .segments
        .iter()
        .map(|seg| {
            let entry = crossing(seg.start_m);
            let exit = crossing(seg.start_m + seg.length_m);
            let on: Vec<&Sample> = ss
                .iter()
                .filter(|s| {
                    s.state.distance_m >= seg.start_m
                        && s.state.distance_m < seg.start_m + seg.length_m
                })
                .collect();
            let opt =
                |f: &dyn Fn(&[&Sample]) -> f64| if on.is_empty() { None } else { Some(f(&on)) };
            SegmentMetric {
                name: seg.name.clone(),
                slope_deg: rad_to_deg(seg.slope_rad),
                length_m: seg.length_m,
                entry_s: entry,
                exit_s: exit,
                traverse_s: entry.zip(exit).map(|(a, b)| b - a),
                min_speed_kmh: opt(&|v| {
                    mps_to_kmh(
                        v.iter()
                            .map(|s| s.state.speed_mps)
                            .fold(f64::INFINITY, f64::min),
                    )
                }),
                mean_abs_error_kmh: opt(&|v| mean(v.iter().map(|s| err_kmh(s)))),
                max_abs_error_kmh: opt(&|v| v.iter().map(|s| err_kmh(s)).fold(0.0, f64::max)),
                exit_overshoot_percent: exit.map(|te| {
                    ss.iter()
                        .filter(|s| t_of(s) >= te && t_of(s) <= te + 20.0 && s.setpoint_mps > 0.0)
                        .map(|s| 100.0 * (s.state.speed_mps - s.setpoint_mps) / s.setpoint_mps)
                        .fold(0.0, f64::max)
                }),
                max_dp_bar: opt(&|v| {
                    pa_to_bar(
                        v.iter()
                            .map(|s| s.state.dp_pa())
                            .fold(f64::NEG_INFINITY, f64::max),
                    )
                }),
            }
        })
        .collect();

    let out_dt = if ss.len() > 1 {
        ss[1].state.t_s - ss[0].state.t_s
    } else {
        trace.step_s
    };
    let (peak_dp, peak_t) =
        ss.iter()
            .map(|s| (s.state.dp_pa(), t_of(s)))
            .fold(
                (f64::NEG_INFINITY, 0.0),
                |a, b| if b.0 > a.0 { b } else { a },
            );
    let last = ss.last();
    Summary {
        scenario: scn.name.clone(),
        mode: mode.into(),
        model: model.into(),
        duration_s: scn.duration_s,
        recorded_s: last.map_or(0.0, |s| s.state.t_s),
        partial: last.is_none_or(|s| s.state.t_s < scn.duration_s - 1.5 * scn.output_period_s),
        step_s: trace.step_s,
        control_period_s: trace.control_period_s,
        phases,
        steps,
        segments,
        peak_dp_bar: pa_to_bar(peak_dp),
        peak_dp_t_s: peak_t,
        engine_rpm_min: rad_s_to_rpm(
            ss.iter()
                .map(|s| s.state.engine_speed_rad_s)
                .fold(f64::INFINITY, f64::min),
        ),
        engine_rpm_max: rad_s_to_rpm(
            ss.iter()
                .map(|s| s.state.engine_speed_rad_s)
                .fold(f64::NEG_INFINITY, f64::max),
        ),
        stroke_saturated_s: ss
            .iter()
            .filter(|s| s.input.stroke_cmd.abs() >= 0.999)
            .count() as f64
            * out_dt,
        relief_open_s: ss.iter().filter(|s| s.out.relief_open).count() as f64 * out_dt,
        engine_energy_mj: last.map_or(0.0, |s| s.engine_energy_j * 1e-6),
        relief_energy_kj: last.map_or(0.0, |s| s.relief_energy_j * 1e-3),
        fuel_g: last.map_or(0.0, |s| s.fuel_g),
        distance_m: last.map_or(0.0, |s| s.state.distance_m),
        final_speed_kmh: last.map_or(0.0, |s| mps_to_kmh(s.state.speed_mps)),
        engine_stalled: last.is_some_and(|s| s.state.engine_stalled),
    }
}

/// How the machine did on the sloped segments, over the time its CoG was
/// on one (the compare table's grade columns).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GradeMetrics {
    /// Largest setpoint − speed (the entry dip); `None` without grades.
    pub max_dip_kmh: Option<f64>,
    /// Mean |setpoint − speed|.
    pub mean_abs_error_kmh: Option<f64>,
}

/// The grade metrics of a run from its summary and trace.
pub fn grade_metrics(s: &Summary, trace: &Trace) -> GradeMetrics {
    let grades: Vec<&SegmentMetric> = s
        .segments
        .iter()
        .filter(|g| g.slope_deg.abs() > 1e-9)
        .collect();
    let on_grade = |x: &Sample| {
        grades.iter().any(|g| {
            g.entry_s.is_some_and(|a| x.state.t_s >= a) && g.exit_s.is_none_or(|b| x.state.t_s < b)
        })
    };
    let errs: Vec<f64> = trace
        .samples
        .iter()
        .filter(|x| on_grade(x))
        .map(|x| mps_to_kmh(x.setpoint_mps - x.state.speed_mps))
        .collect();
    GradeMetrics {
        max_dip_kmh: errs.iter().copied().reduce(f64::max),
        mean_abs_error_kmh: (!errs.is_empty())
            .then(|| errs.iter().map(|e| e.abs()).sum::<f64>() / errs.len() as f64),
    }
}
