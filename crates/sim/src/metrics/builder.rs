//! [`SummaryBuilder`]: the summary made sample by sample, with the
//! accumulators of its phases, steps and segments.

use super::{
    CycleMetric, CyclePhaseMetric, GradeMetrics, Phase, SegmentMetric, StepMetric, Summary,
};
use crate::runner::SampleSink;
use crate::scenario::Scenario;
use crate::signals::Sample;
use wl_model::units::{mps_to_kmh, pa_to_bar, rad_s_to_rpm, rad_to_deg};

fn mean(sum: f64, n: u64) -> f64 {
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

fn err_kmh(s: &Sample) -> f64 {
    mps_to_kmh((s.setpoint_mps - s.state.speed_mps).abs())
}

/// A phase's steady window `(from, to]` and what fell into it.
#[derive(Debug, Clone)]
struct PhaseAcc {
    setpoint_kmh: f64,
    engine_rpm_cmd: Option<f64>,
    stroke_percent_cmd: Option<f64>,
    start_s: f64,
    end_s: f64,
    from_s: f64,
    n: u64,
    speed: f64,
    engine: f64,
    dp: f64,
    dp_max: f64,
    dp_min: f64,
    err: f64,
    err_max: f64,
}

/// A setpoint step's window `(t0, t1]` and what fell into it.
#[derive(Debug, Clone)]
struct StepAcc {
    t0_s: f64,
    t1_s: f64,
    from_mps: f64,
    to_mps: f64,
    n: u64,
    beyond: f64,
    any_out: bool,
    /// Out of the band at the latest sample seen.
    out_now: bool,
    /// Time of the first sample back in the band after the last one out.
    back_in_s: Option<f64>,
}

/// A terrain segment and what happened on it.
#[derive(Debug, Clone)]
struct SegmentAcc {
    name: String,
    slope_rad: f64,
    start_m: f64,
    length_m: f64,
    entry_s: Option<f64>,
    exit_s: Option<f64>,
    n: u64,
    min_speed: f64,
    err: f64,
    err_max: f64,
    dp_max: f64,
    exit_overshoot: Option<f64>,
}

/// One phase of a loading cycle: its tracking error.
#[derive(Debug, Clone, Default)]
struct CyclePhaseAcc {
    n: u64,
    err: f64,
    err_max: f64,
}

/// One loading cycle and what happened in it. The energies and the fuel
/// are the run's totals at its first and last sample, so the cycle gets
/// what was spent between the last sample before it and its last one.
#[derive(Debug, Clone)]
struct CycleAcc {
    start_s: f64,
    end_s: f64,
    /// Totals (fuel g, engine energy J, path m) at the sample before the cycle.
    before: Option<(f64, f64, f64)>,
    /// The same at its last sample.
    last: Option<(f64, f64, f64)>,
    distance_m: f64,
    dp_max: f64,
    relief: u64,
    phases: Vec<CyclePhaseAcc>,
}

/// Walks disjoint windows sorted in time with a cursor: samples come in
/// time order, so each sample is offered to the one window that can hold it.
fn window_at<'a, T>(
    ws: &'a mut [T],
    at: &mut usize,
    t: f64,
    end: impl Fn(&T) -> f64,
) -> Option<&'a mut T> {
    while *at < ws.len() && t > end(&ws[*at]) {
        *at += 1;
    }
    ws.get_mut(*at)
}

/// The summary computed as the samples stream by (a [`SampleSink`]): its
/// memory is the scenario's phases, steps and segments, never the trace, so
/// a day-long run at 1 ms is summarised in a few kilobytes. [`summarize`](super::summarize)
/// feeds it a whole trace; both give the same numbers.
#[derive(Debug, Clone)]
pub struct SummaryBuilder {
    scenario: String,
    duration_s: f64,
    output_period_s: f64,
    phases: Vec<PhaseAcc>,
    phase_at: usize,
    steps: Vec<StepAcc>,
    step_at: usize,
    segments: Vec<SegmentAcc>,
    first_t: [Option<f64>; 2],
    peak: (f64, f64),
    engine_min: f64,
    engine_max: f64,
    saturated: u64,
    relief: u64,
    last: Option<Sample>,
    grade_n: u64,
    grade_abs_err: f64,
    grade_dip: Option<f64>,
    all_abs_err: f64,
    n: u64,
    cycle: Option<crate::scenario::Cycle>,
    cycles: Vec<CycleAcc>,
    /// Totals (fuel g, engine energy J, path m) and time of the last sample.
    totals: (f64, f64, f64),
    last_t: Option<f64>,
}

impl SummaryBuilder {
    /// A summary of a run of `scn` to come.
    pub fn new(scn: &Scenario) -> Self {
        let mut cuts: Vec<f64> = scn.setpoint_mps.change_times().collect();
        if let Some(c) = &scn.commands {
            cuts.extend(c.engine_speed_rad_s.change_times());
            cuts.extend(c.stroke.change_times());
        }
        cuts.push(0.0);
        cuts.push(scn.duration_s);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let phases = cuts
            .windows(2)
            .map(|w| PhaseAcc {
                setpoint_kmh: mps_to_kmh(scn.setpoint_mps.at(w[0])),
                engine_rpm_cmd: scn
                    .commands
                    .as_ref()
                    .map(|c| rad_s_to_rpm(c.engine_speed_rad_s.at(w[0]))),
                stroke_percent_cmd: scn.commands.as_ref().map(|c| 100.0 * c.stroke.at(w[0])),
                start_s: w[0],
                end_s: w[1],
                from_s: w[1] - (0.3 * (w[1] - w[0])).min(5.0),
                n: 0,
                speed: 0.0,
                engine: 0.0,
                dp: 0.0,
                dp_max: f64::NEG_INFINITY,
                dp_min: f64::INFINITY,
                err: 0.0,
                err_max: 0.0,
            })
            .collect();
        let changes: Vec<f64> = scn.setpoint_mps.change_times().collect();
        let steps = changes
            .iter()
            .enumerate()
            .map(|(i, &t0)| StepAcc {
                t0_s: t0,
                t1_s: changes.get(i + 1).copied().unwrap_or(scn.duration_s),
                from_mps: scn.setpoint_mps.at(t0 - 1e-9),
                to_mps: scn.setpoint_mps.at(t0),
                n: 0,
                beyond: 0.0,
                any_out: false,
                out_now: false,
                back_in_s: None,
            })
            .collect();
        let segments = scn
            .terrain
            .segments()
            .iter()
            .map(|seg| SegmentAcc {
                name: seg.name.clone(),
                slope_rad: seg.slope_rad,
                start_m: seg.start_m,
                length_m: seg.length_m,
                entry_s: None,
                exit_s: None,
                n: 0,
                min_speed: f64::INFINITY,
                err: 0.0,
                err_max: 0.0,
                dp_max: f64::NEG_INFINITY,
                exit_overshoot: None,
            })
            .collect();
        Self {
            scenario: scn.name.clone(),
            duration_s: scn.duration_s,
            output_period_s: scn.output_period_s,
            phases,
            phase_at: 0,
            steps,
            step_at: 0,
            segments,
            first_t: [None; 2],
            peak: (f64::NEG_INFINITY, 0.0),
            engine_min: f64::INFINITY,
            engine_max: f64::NEG_INFINITY,
            saturated: 0,
            relief: 0,
            last: None,
            grade_n: 0,
            grade_abs_err: 0.0,
            grade_dip: None,
            all_abs_err: 0.0,
            n: 0,
            cycles: scn.cycle.as_ref().map_or_else(Vec::new, |c| {
                (0..c.count)
                    .map(|k| CycleAcc {
                        start_s: c.phase_start_s(k, 0),
                        end_s: c.phase_start_s(k + 1, 0),
                        before: None,
                        last: None,
                        distance_m: 0.0,
                        dp_max: 0.0,
                        relief: 0,
                        phases: vec![CyclePhaseAcc::default(); c.phases.len()],
                    })
                    .collect()
            }),
            cycle: scn.cycle.clone(),
            totals: (0.0, 0.0, 0.0),
            last_t: None,
        }
    }

    /// A sample's share of its loading cycle (the cycle at the time it
    /// was recorded, less one output period: the sample at a phase's end
    /// belongs to it, as a step's state does to the step).
    fn push_cycle(&mut self, s: &Sample) {
        let t = s.state.t_s;
        let dt = self.last_t.map_or(0.0, |l| t - l);
        let before = self.totals;
        self.totals = (s.fuel_g, s.engine_energy_j, s.state.distance_m);
        self.last_t = Some(t);
        let Some((k, j)) = self
            .cycle
            .as_ref()
            .and_then(|c| c.at(t - 0.5 * self.output_period_s))
        else {
            return;
        };
        let Some(acc) = self.cycles.get_mut(k) else {
            return;
        };
        acc.before.get_or_insert(before);
        acc.last = Some(self.totals);
        acc.distance_m += s.state.speed_mps.abs() * dt;
        acc.dp_max = acc.dp_max.max(s.state.dp_pa().abs());
        acc.relief += u64::from(s.out.relief_open);
        if let Some(p) = acc.phases.get_mut(j) {
            let e = mps_to_kmh((s.command.terms.reference_mps - s.state.speed_mps).abs());
            p.n += 1;
            p.err += e;
            p.err_max = p.err_max.max(e);
        }
    }

    /// Takes the next sample (in time order).
    pub fn push(&mut self, s: &Sample) {
        let t = s.state.t_s;
        let dp = s.state.dp_pa();
        let err = err_kmh(s);
        self.n += 1;
        self.all_abs_err += err;
        if self.first_t[0].is_none() {
            self.first_t[0] = Some(t);
        } else if self.first_t[1].is_none() {
            self.first_t[1] = Some(t);
        }
        if let Some(p) = window_at(&mut self.phases, &mut self.phase_at, t, |p| p.end_s) {
            if t > p.from_s {
                p.n += 1;
                p.speed += s.state.speed_mps;
                p.engine += s.state.engine_speed_rad_s;
                p.dp += dp;
                p.dp_max = p.dp_max.max(dp);
                p.dp_min = p.dp_min.min(dp);
                p.err += err;
                p.err_max = p.err_max.max(err);
            }
        }
        if let Some(st) = window_at(&mut self.steps, &mut self.step_at, t, |st| st.t1_s) {
            if t > st.t0_s {
                let size = st.to_mps - st.from_mps;
                st.n += 1;
                st.beyond = st
                    .beyond
                    .max((s.state.speed_mps - st.to_mps) * size.signum());
                if (s.state.speed_mps - st.to_mps).abs() > 0.02 * size.abs() {
                    st.any_out = true;
                    st.out_now = true;
                    st.back_in_s = None;
                } else if st.out_now {
                    st.out_now = false;
                    st.back_in_s = Some(t);
                }
            }
        }
        let d = s.state.distance_m;
        let mut on_grade = false;
        for g in &mut self.segments {
            if g.entry_s.is_none() && d >= g.start_m {
                g.entry_s = Some(t);
            }
            if g.exit_s.is_none() && d >= g.start_m + g.length_m {
                g.exit_s = Some(t);
                g.exit_overshoot = Some(0.0);
            }
            if d >= g.start_m && d < g.start_m + g.length_m {
                g.n += 1;
                g.min_speed = g.min_speed.min(s.state.speed_mps);
                g.err += err;
                g.err_max = g.err_max.max(err);
                g.dp_max = g.dp_max.max(dp);
            }
            if let (Some(te), Some(o)) = (g.exit_s, g.exit_overshoot.as_mut()) {
                if t >= te && t <= te + 20.0 && s.setpoint_mps > 0.0 {
                    *o = o.max(100.0 * (s.state.speed_mps - s.setpoint_mps) / s.setpoint_mps);
                }
            }
            // On a grade from the sample that reached it to the one before
            // the sample that left it (as the compare table counts it).
            if rad_to_deg(g.slope_rad).abs() > 1e-9
                && g.entry_s.is_some()
                && g.exit_s.is_none_or(|b| t < b)
            {
                on_grade = true;
            }
        }
        if on_grade {
            let e = mps_to_kmh(s.setpoint_mps - s.state.speed_mps);
            self.grade_n += 1;
            self.grade_abs_err += e.abs();
            self.grade_dip = Some(self.grade_dip.map_or(e, |m| m.max(e)));
        }
        if dp > self.peak.0 {
            self.peak = (dp, t);
        }
        self.engine_min = self.engine_min.min(s.state.engine_speed_rad_s);
        self.engine_max = self.engine_max.max(s.state.engine_speed_rad_s);
        self.saturated += u64::from(s.input.stroke_cmd.abs() >= 0.999);
        self.relief += u64::from(s.out.relief_open);
        self.push_cycle(s);
        match &mut self.last {
            Some(l) => l.clone_from(s),
            None => self.last = Some(s.clone()),
        }
    }

    /// How the run did on the grades (the compare table's columns).
    pub fn grade_metrics(&self) -> GradeMetrics {
        GradeMetrics {
            max_dip_kmh: self.grade_dip,
            mean_abs_error_kmh: (self.grade_n > 0)
                .then(|| self.grade_abs_err / self.grade_n as f64),
        }
    }

    /// Mean |setpoint − speed| over every sample, km/h.
    pub fn mean_abs_error_kmh(&self) -> f64 {
        self.all_abs_err / self.n.max(1) as f64
    }

    /// The summary of what was pushed; `step_s` and `control_period_s` as
    /// the run used them.
    pub fn finish(&self, mode: &str, model: &str, step_s: f64, control_period_s: f64) -> Summary {
        let phases = self
            .phases
            .iter()
            .filter(|p| p.n > 0)
            .map(|p| Phase {
                start_s: p.start_s,
                end_s: p.end_s,
                setpoint_kmh: p.setpoint_kmh,
                engine_rpm_cmd: p.engine_rpm_cmd,
                stroke_percent_cmd: p.stroke_percent_cmd,
                steady_from_s: p.from_s,
                steady_speed_kmh: mps_to_kmh(mean(p.speed, p.n)),
                steady_engine_rpm: rad_s_to_rpm(mean(p.engine, p.n)),
                steady_dp_bar: pa_to_bar(mean(p.dp, p.n)),
                steady_dp_ripple_bar: pa_to_bar(p.dp_max - p.dp_min),
                mean_abs_error_kmh: mean(p.err, p.n),
                max_abs_error_kmh: p.err_max,
            })
            .collect();
        let steps = self
            .steps
            .iter()
            .filter(|st| st.n > 0 && st.to_mps != st.from_mps)
            .map(|st| {
                let size = st.to_mps - st.from_mps;
                StepMetric {
                    t_s: st.t0_s,
                    from_kmh: mps_to_kmh(st.from_mps),
                    to_kmh: mps_to_kmh(st.to_mps),
                    overshoot_percent: 100.0 * st.beyond / size.abs(),
                    settling_time_2pct_s: if !st.any_out {
                        Some(0.0)
                    } else {
                        st.back_in_s.map(|t| t - st.t0_s)
                    },
                }
            })
            .collect();
        let segments = self
            .segments
            .iter()
            .map(|g| {
                let opt = |v: f64| (g.n > 0).then_some(v);
                SegmentMetric {
                    name: g.name.clone(),
                    slope_deg: rad_to_deg(g.slope_rad),
                    length_m: g.length_m,
                    entry_s: g.entry_s,
                    exit_s: g.exit_s,
                    traverse_s: g.entry_s.zip(g.exit_s).map(|(a, b)| b - a),
                    min_speed_kmh: opt(mps_to_kmh(g.min_speed)),
                    mean_abs_error_kmh: opt(mean(g.err, g.n)),
                    max_abs_error_kmh: opt(g.err_max),
                    max_dp_bar: opt(pa_to_bar(g.dp_max)),
                    exit_overshoot_percent: g.exit_overshoot,
                }
            })
            .collect();
        let out_dt = match self.first_t {
            [Some(a), Some(b)] => b - a,
            _ => step_s,
        };
        let cycles = match &self.cycle {
            None => Vec::new(),
            Some(c) => self
                .cycles
                .iter()
                .enumerate()
                .filter_map(|(k, acc)| {
                    let (b, l) = (acc.before?, acc.last?);
                    Some(CycleMetric {
                        index: k,
                        start_s: acc.start_s,
                        end_s: acc.end_s,
                        time_s: acc.end_s - acc.start_s,
                        distance_m: acc.distance_m,
                        net_distance_m: l.2 - b.2,
                        fuel_g: l.0 - b.0,
                        engine_energy_kj: (l.1 - b.1) * 1e-3,
                        peak_dp_bar: pa_to_bar(acc.dp_max),
                        relief_open_s: acc.relief as f64 * out_dt,
                        phases: c
                            .phases
                            .iter()
                            .zip(&acc.phases)
                            .map(|(p, a)| CyclePhaseMetric {
                                name: p.name.clone(),
                                mean_abs_tracking_error_kmh: mean(a.err, a.n),
                                max_abs_tracking_error_kmh: a.err_max,
                            })
                            .collect(),
                    })
                })
                .collect(),
        };
        let last = self.last.as_ref();
        Summary {
            scenario: self.scenario.clone(),
            mode: mode.into(),
            model: model.into(),
            duration_s: self.duration_s,
            recorded_s: last.map_or(0.0, |s| s.state.t_s),
            partial: last
                .is_none_or(|s| s.state.t_s < self.duration_s - 1.5 * self.output_period_s),
            step_s,
            control_period_s,
            phases,
            steps,
            segments,
            peak_dp_bar: pa_to_bar(self.peak.0),
            peak_dp_t_s: self.peak.1,
            engine_rpm_min: rad_s_to_rpm(self.engine_min),
            engine_rpm_max: rad_s_to_rpm(self.engine_max),
            stroke_saturated_s: self.saturated as f64 * out_dt,
            relief_open_s: self.relief as f64 * out_dt,
            engine_energy_mj: last.map_or(0.0, |s| s.engine_energy_j * 1e-6),
            relief_energy_kj: last.map_or(0.0, |s| s.relief_energy_j * 1e-3),
            brake_energy_kj: last.map_or(0.0, |s| s.brake_energy_j * 1e-3),
            fuel_g: last.map_or(0.0, |s| s.fuel_g),
            distance_m: last.map_or(0.0, |s| s.state.distance_m),
            final_speed_kmh: last.map_or(0.0, |s| mps_to_kmh(s.state.speed_mps)),
            engine_stalled: last.is_some_and(|s| s.state.engine_stalled),
            cycles,
        }
    }
}

impl SampleSink for SummaryBuilder {
    fn sample(&mut self, s: &Sample) {
        self.push(s);
    }
}
