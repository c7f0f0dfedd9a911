//! The run's SVG figures, laid out like the thesis's figures 36-37 and 41-45.

use anyhow::{Context, Result};
use std::path::Path;
use wl_analysis::plot::{write_svg, ColumnDecimator, Figure, LineStyle, Panel, Series};
use wl_model::units::{mps_to_kmh, pa_to_bar, rad_s_to_rpm, rad_to_deg};
use wl_model::WHEEL_NAMES;
use wl_sim::{FaultKind, Sample, SampleSink, Scenario, Summary};

/// The width the run's figures are drawn at, so one decimator column is
/// one pixel column (the plot area is a little narrower).
const FIGURE_WIDTH_PX: usize = 1000;

/// The curves the figures draw: what each one reads from a sample.
const CHANNELS: [fn(&Sample) -> f64; 18] = [
    |s| mps_to_kmh(s.setpoint_mps),
    |s| mps_to_kmh(s.state.speed_mps),
    |s| pa_to_bar(s.state.dp_pa()),
    |s| 100.0 * s.input.stroke_cmd,
    |s| 100.0 * s.state.stroke,
    |s| 100.0 * s.command.terms.open_loop_stroke,
    |s| rad_s_to_rpm(s.input.engine_speed_cmd_rad_s),
    |s| rad_s_to_rpm(s.state.engine_speed_rad_s),
    |s| rad_to_deg(s.input.pitch_rad),
    |s| rad_s_to_rpm(s.state.wheel_speed_rad_s[0]),
    |s| rad_s_to_rpm(s.state.wheel_speed_rad_s[1]),
    |s| rad_s_to_rpm(s.state.wheel_speed_rad_s[2]),
    |s| rad_s_to_rpm(s.state.wheel_speed_rad_s[3]),
    |s| s.out.slip[0].clamp(-2.0, 2.0),
    |s| s.out.slip[1].clamp(-2.0, 2.0),
    |s| s.out.slip[2].clamp(-2.0, 2.0),
    |s| s.out.slip[3].clamp(-2.0, 2.0),
    |s| s.input.resistance_n / 1000.0,
];

/// Indices into [`CHANNELS`].
#[derive(Clone, Copy)]
enum Ch {
    SetpointKmh,
    SpeedKmh,
    DpBar,
    StrokeCmdPct,
    StrokePct,
    OpenLoopStrokePct,
    EngineCmdRpm,
    EngineRpm,
    PitchDeg,
    Wheel0Rpm,
}

/// First slip channel.
const SLIP0: usize = Ch::Wheel0Rpm as usize + 4;
/// The pile's resistance (kN).
const RESISTANCE: usize = SLIP0 + 4;

/// One loading cycle drawn on its own (`plots/cycle.svg`): the curves
/// gathered over its time alone, and its phases.
struct CycleFigure {
    index: usize,
    from_s: f64,
    phases: Vec<(f64, f64, String)>,
    channels: Vec<ColumnDecimator>,
}

impl CycleFigure {
    /// The cycle [`crate::compare::CYCLE_SHOWN`] of `scn` (its last when it
    /// has fewer), if it has a cycle.
    fn of(scn: &Scenario) -> Option<Self> {
        let c = scn.cycle.as_ref().filter(|c| c.count > 0)?;
        let k = crate::compare::CYCLE_SHOWN.min(c.count - 1);
        let from_s = c.phase_start_s(k, 0);
        let to_s = c.phase_start_s(k + 1, 0).min(scn.duration_s);
        Some(Self {
            index: k,
            from_s,
            phases: (0..c.phases.len())
                .map(|j| {
                    (
                        c.phase_start_s(k, j),
                        c.phase_start_s(k, j + 1).min(to_s),
                        c.phases[j].name.clone(),
                    )
                })
                .collect(),
            channels: CHANNELS
                .iter()
                .map(|_| ColumnDecimator::new(from_s, to_s, FIGURE_WIDTH_PX))
                .collect(),
        })
    }

    fn to_s(&self) -> f64 {
        self.phases.last().map_or(self.from_s, |p| p.1)
    }
}

/// The run's figures, gathered while the samples stream by: every curve
/// min/max-decimated to the figure's pixel columns over the scenario's
/// duration (peaks survive, memory stays a few hundred kilobytes however
/// long the run), and the fault windows the trace records.
pub struct RunPlots {
    scn: Scenario,
    channels: Vec<ColumnDecimator>,
    fault_from: [Option<f64>; 4],
    faults: Vec<(f64, f64, FaultKind)>,
    last_t: Option<f64>,
    cycle: Option<CycleFigure>,
}

impl RunPlots {
    /// Ready for a run of `scn`.
    pub fn new(scn: &Scenario) -> Self {
        Self {
            scn: scn.clone(),
            channels: CHANNELS
                .iter()
                .map(|_| ColumnDecimator::new(0.0, scn.duration_s, FIGURE_WIDTH_PX))
                .collect(),
            fault_from: [None; 4],
            faults: Vec::new(),
            last_t: None,
            cycle: CycleFigure::of(scn),
        }
    }

    /// Writes `out/plots/*.svg`, on two threads when `split` (the
    /// figures take a tenth of a batch run, and they are independent).
    pub fn write(self, summary: &Summary, out: &Path, split: bool) -> Result<()> {
        let scn = &self.scn;
        let mut faults = self.faults;
        for (i, k) in FaultKind::ALL.into_iter().enumerate() {
            if let (Some(a), Some(last)) = (self.fault_from[i], self.last_t) {
                faults.push((a, last, k));
            }
        }
        // By kind, then time: the shades' order (and so their tints).
        faults.sort_by_key(|f| FaultKind::ALL.iter().position(|k| *k == f.2));
        let curves: Vec<(Vec<f64>, Vec<f64>)> =
            self.channels.into_iter().map(|d| d.finish()).collect();
        let mut figs = figures(scn, &curves, summary, &faults);
        if let Some(c) = self.cycle {
            figs.push(("cycle.svg", cycle_figure(scn, c, summary)));
        }
        let dir = out.join("plots");
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        write_figures(&dir, figs, split)
    }
}

/// Writes each figure to `dir`; with `split`, half of them (by panels,
/// the drawing's cost) on a second thread. The files are the same bytes.
fn write_figures(dir: &Path, figs: Vec<(&'static str, Figure)>, split: bool) -> Result<()> {
    let write = |figs: Vec<(&'static str, Figure)>| -> Result<()> {
        for (name, f) in figs {
            let path = dir.join(name);
            write_svg(&f, &path).with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(())
    };
    if !split {
        return write(figs);
    }
    // Greedy by panel count, largest first: two loads within one panel.
    let mut figs = figs;
    figs.sort_by_key(|(_, f)| std::cmp::Reverse(f.panels.len()));
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let (mut load_a, mut load_b) = (0, 0);
    for fig in figs {
        if load_a <= load_b {
            load_a += fig.1.panels.len();
            a.push(fig);
        } else {
            load_b += fig.1.panels.len();
            b.push(fig);
        }
    }
    std::thread::scope(|scope| {
        let other = scope.spawn(|| write(b));
        let mine = write(a);
        let theirs = other
            .join()
            .unwrap_or_else(|_| Err(anyhow::anyhow!("the thread drawing the plots panicked")));
        mine.and(theirs)
    })
}

impl SampleSink for RunPlots {
    fn sample(&mut self, s: &Sample) {
        let t = s.state.t_s;
        for (d, f) in self.channels.iter_mut().zip(CHANNELS) {
            d.push(t, f(s));
        }
        if let Some(c) = self
            .cycle
            .as_mut()
            .filter(|c| t >= c.from_s && t <= c.to_s())
        {
            for (d, f) in c.channels.iter_mut().zip(CHANNELS) {
                d.push(t, f(s));
            }
        }
        for (i, k) in FaultKind::ALL.into_iter().enumerate() {
            match (s.faults_injected.has(k), self.fault_from[i]) {
                (true, None) => self.fault_from[i] = Some(t),
                (false, Some(a)) => {
                    self.faults.push((a, t, k));
                    self.fault_from[i] = None;
                }
                _ => {}
            }
        }
        self.last_t = Some(t);
    }
}

/// The overview's four panels of `curves`: speed, pressure, stroke (the
/// optimiser's too when a controller runs), engine.
fn panels(curves: &[(Vec<f64>, Vec<f64>)], controlled: bool) -> [Panel; 4] {
    let series = |label: &str, c: Ch| {
        let (x, y) = &curves[c as usize];
        Series::new(label, x.clone(), y.clone())
    };
    let mut stroke = Panel::new("Pump displacement setting", "stroke [%]")
        .with_series(series("command", Ch::StrokeCmdPct).with_style(LineStyle::Dashed))
        .with_series(series("swash plate", Ch::StrokePct));
    if controlled {
        stroke = stroke.with_series(
            series("optimiser (open loop)", Ch::OpenLoopStrokePct).with_style(LineStyle::Dotted),
        );
    }
    [
        Panel::new("Machine speed", "speed [km/h]")
            .with_series(series("setpoint", Ch::SetpointKmh).with_style(LineStyle::Dashed))
            .with_series(series("speed", Ch::SpeedKmh)),
        Panel::new("Differential pressure across the pump", "Δp [bar]")
            .with_series(series("Δp", Ch::DpBar)),
        stroke,
        Panel::new("Diesel engine speed", "engine [rpm]")
            .with_series(series("setpoint", Ch::EngineCmdRpm).with_style(LineStyle::Dashed))
            .with_series(series("engine", Ch::EngineRpm)),
    ]
}

/// `plots/cycle.svg`: one loading cycle, its phases shaded, the overview's
/// panels and the pile's resistance.
fn cycle_figure(scn: &Scenario, c: CycleFigure, summary: &Summary) -> Figure {
    let curves: Vec<(Vec<f64>, Vec<f64>)> = c.channels.into_iter().map(|d| d.finish()).collect();
    let mut fig = Figure::new(
        format!(
            "{}: cycle {} of {} ({} model, {})",
            scn.name,
            c.index + 1,
            scn.cycle.as_ref().map_or(0, |k| k.count),
            summary.model,
            summary.mode
        ),
        "time [s]",
    );
    for (a, b, name) in &c.phases {
        fig = fig.with_shade(*a, *b, name.clone());
    }
    for p in panels(&curves, summary.mode != "fixed") {
        fig = fig.with_panel(p);
    }
    let (x, y) = &curves[RESISTANCE];
    fig = fig.with_panel(
        Panel::new("The pile's resistance", "resistance [kN]").with_series(Series::new(
            "resistance",
            x.clone(),
            y.clone(),
        )),
    );
    fig
}

/// The run's figures and their file names.
fn figures(
    scn: &Scenario,
    curves: &[(Vec<f64>, Vec<f64>)],
    summary: &Summary,
    faults: &[(f64, f64, FaultKind)],
) -> Vec<(&'static str, Figure)> {
    let series = |label: &str, c: Ch| {
        let (x, y) = &curves[c as usize];
        Series::new(label, x.clone(), y.clone())
    };
    let controlled = summary.mode != "fixed";
    let [speed, pressure, stroke, engine] = panels(curves, controlled);
    let title = format!(
        "{}: {} ({} model, {})",
        scn.name, scn.description, summary.model, summary.mode
    );
    let end = scn.duration_s;
    let fig = |t: &str| shaded(Figure::new(t, "time [s]"), summary, faults, end);

    let overview = fig(&title)
        .with_panel(speed.clone())
        .with_panel(pressure.clone())
        .with_panel(stroke.clone())
        .with_panel(engine.clone())
        .with_panel(
            Panel::new("Terrain pitch under the machine", "pitch [deg]")
                .with_series(series("pitch", Ch::PitchDeg)),
        );
    let mut figs = vec![
        ("overview.svg", overview),
        ("speed.svg", fig(&title).with_panel(speed)),
        ("pressure.svg", fig(&title).with_panel(pressure)),
        ("stroke.svg", fig(&title).with_panel(stroke)),
        ("engine.svg", fig(&title).with_panel(engine)),
    ];

    let mut wheels = Panel::new("Wheel-motor speeds", "motor [rpm]");
    let mut slips = Panel::new("Tire slip ratio", "slip [-]");
    for (i, w) in WHEEL_NAMES.iter().enumerate() {
        let (x, y) = &curves[Ch::Wheel0Rpm as usize + i];
        wheels = wheels.with_series(Series::new(*w, x.clone(), y.clone()));
        let (x, y) = &curves[SLIP0 + i];
        slips = slips.with_series(Series::new(*w, x.clone(), y.clone()));
    }
    figs.push((
        "wheels.svg",
        fig(&title).with_panel(wheels).with_panel(slips),
    ));

    if let Some(cmds) = &scn.commands {
        // Steady speed against the command that was stepped (thesis figs. 36-37).
        let by_stroke = cmds.stroke.steps.len() > 1;
        let (xs, label): (Vec<f64>, &str) = if by_stroke {
            (
                summary
                    .phases
                    .iter()
                    .filter_map(|p| p.stroke_percent_cmd)
                    .collect(),
                "pump stroke [%]",
            )
        } else {
            (
                summary
                    .phases
                    .iter()
                    .filter_map(|p| p.engine_rpm_cmd)
                    .collect(),
                "engine speed [rpm]",
            )
        };
        let ys: Vec<f64> = summary.phases.iter().map(|p| p.steady_speed_kmh).collect();
        if xs.len() == ys.len() && xs.len() > 1 {
            let f = Figure::new(format!("{}: steady speed", scn.name), label).with_panel(
                Panel::new("Steady speed on level ground", "speed [km/h]").with_series(
                    Series::new("steady speed", xs, ys).with_style(LineStyle::LinePoints),
                ),
            );
            figs.push(("steady.svg", f));
        }
    }
    figs
}

fn shaded(
    mut fig: Figure,
    summary: &Summary,
    faults: &[(f64, f64, FaultKind)],
    end_s: f64,
) -> Figure {
    for (a, b, k) in faults {
        fig = fig.with_shade(*a, *b, format!("fault {}", k.name()));
    }
    for seg in &summary.segments {
        if seg.slope_deg.abs() < 1e-9 {
            continue;
        }
        if let Some(a) = seg.entry_s {
            fig = fig.with_shade(
                a,
                seg.exit_s.unwrap_or(end_s),
                format!("{} {:.0}°", seg.name, seg.slope_deg),
            );
        }
    }
    fig
}
