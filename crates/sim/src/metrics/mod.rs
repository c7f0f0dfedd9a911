//! The summary of a run: steady speeds, step metrics, terrain traverse,
//! pressures, engine range, saturation and energy.
//!
//! The summary's shape is here; `builder` makes it from the samples as
//! they come (the batch run streams them, a recorded trace is replayed).

mod builder;

pub use builder::SummaryBuilder;

use crate::runner::Trace;
use crate::scenario::Scenario;
use serde::Serialize;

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

/// How the machine tracked its reference in one phase of a loading cycle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CyclePhaseMetric {
    /// Phase name (as the scenario's cycle names it).
    pub name: String,
    /// Mean |reference − speed| over the phase.
    pub mean_abs_tracking_error_kmh: f64,
    /// Largest |reference − speed| in the phase.
    pub max_abs_tracking_error_kmh: f64,
}

/// One loading cycle (the scenario's `cycle`): its time, path, fuel and
/// energy, pressure, and the tracking in each phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleMetric {
    /// Which cycle (0 first).
    pub index: usize,
    /// Start time.
    pub start_s: f64,
    /// End time.
    pub end_s: f64,
    /// `end_s − start_s` (the operator's cycle: the phases' times).
    pub time_s: f64,
    /// Distance driven, forwards and backwards (|speed| integrated).
    pub distance_m: f64,
    /// Path position at the end less at the start (0: back where it began).
    pub net_distance_m: f64,
    /// Fuel burnt in the cycle.
    pub fuel_g: f64,
    /// Energy the engine delivered in the cycle.
    pub engine_energy_kj: f64,
    /// Highest |differential pressure| in the cycle.
    pub peak_dp_bar: f64,
    /// Time a relief valve was open in the cycle.
    pub relief_open_s: f64,
    /// Each phase's tracking, in the cycle's order.
    pub phases: Vec<CyclePhaseMetric>,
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
    /// Heat the service brakes took in.
    pub brake_energy_kj: f64,
    /// Fuel burnt (engine BSFC map, `machine.engine.bsfc`).
    pub fuel_g: f64,
    /// Distance travelled.
    pub distance_m: f64,
    /// Speed at the end.
    pub final_speed_kmh: f64,
    /// The engine stalled.
    pub engine_stalled: bool,
    /// Each loading cycle (scenarios with a `cycle`; absent otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cycles: Vec<CycleMetric>,
}

/// Computes the summary of `trace` for `scn`.
pub fn summarize(scn: &Scenario, trace: &Trace, mode: &str, model: &str) -> Summary {
    let mut b = SummaryBuilder::new(scn);
    for s in &trace.samples {
        b.push(s);
    }
    b.finish(mode, model, trace.step_s, trace.control_period_s)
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

/// The grade metrics of a run of `scn` from its trace
/// ([`SummaryBuilder::grade_metrics`] over every sample).
pub fn grade_metrics(scn: &Scenario, trace: &Trace) -> GradeMetrics {
    let mut b = SummaryBuilder::new(scn);
    for s in &trace.samples {
        b.push(s);
    }
    b.grade_metrics()
}
