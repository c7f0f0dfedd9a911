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
const CHANNELS: [fn(&Sample) -> f64; 17] = [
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
        }
    }

    /// Writes `out/plots/*.svg`.
    pub fn write(self, summary: &Summary, out: &Path) -> Result<()> {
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
        draw(scn, &curves, summary, &faults, out)
    }
}

impl SampleSink for RunPlots {
    fn sample(&mut self, s: &Sample) {
        let t = s.state.t_s;
        for (d, f) in self.channels.iter_mut().zip(CHANNELS) {
            d.push(t, f(s));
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

fn draw(
    scn: &Scenario,
    curves: &[(Vec<f64>, Vec<f64>)],
    summary: &Summary,
    faults: &[(f64, f64, FaultKind)],
    out: &Path,
) -> Result<()> {
    let series = |label: &str, c: Ch| {
        let (x, y) = &curves[c as usize];
        Series::new(label, x.clone(), y.clone())
    };
    let speed_panel = || {
        Panel::new("Machine speed", "speed [km/h]")
            .with_series(series("setpoint", Ch::SetpointKmh).with_style(LineStyle::Dashed))
            .with_series(series("speed", Ch::SpeedKmh))
    };
    let pressure_panel = || {
        Panel::new("Differential pressure across the pump", "Δp [bar]")
            .with_series(series("Δp", Ch::DpBar))
    };
    let controlled = summary.mode != "fixed";
    let stroke_panel = || {
        let mut p = Panel::new("Pump displacement setting", "stroke [%]")
            .with_series(series("command", Ch::StrokeCmdPct).with_style(LineStyle::Dashed))
            .with_series(series("swash plate", Ch::StrokePct));
        if controlled {
            p = p.with_series(
                series("optimiser (open loop)", Ch::OpenLoopStrokePct)
                    .with_style(LineStyle::Dotted),
            );
        }
        p
    };
    let engine_panel = || {
        Panel::new("Diesel engine speed", "engine [rpm]")
            .with_series(series("setpoint", Ch::EngineCmdRpm).with_style(LineStyle::Dashed))
            .with_series(series("engine", Ch::EngineRpm))
    };

    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let title = format!(
        "{}: {} ({} model, {})",
        scn.name, scn.description, summary.model, summary.mode
    );
    let end = scn.duration_s;
    let fig = |t: &str| shaded(Figure::new(t, "time [s]"), summary, faults, end);

    let overview = fig(&title)
        .with_panel(speed_panel())
        .with_panel(pressure_panel())
        .with_panel(stroke_panel())
        .with_panel(engine_panel())
        .with_panel(
            Panel::new("Terrain pitch under the machine", "pitch [deg]")
                .with_series(series("pitch", Ch::PitchDeg)),
        );
    let singles = [
        ("overview.svg", overview),
        ("speed.svg", fig(&title).with_panel(speed_panel())),
        ("pressure.svg", fig(&title).with_panel(pressure_panel())),
        ("stroke.svg", fig(&title).with_panel(stroke_panel())),
        ("engine.svg", fig(&title).with_panel(engine_panel())),
    ];
    for (name, f) in singles {
        write_svg(&f, &dir.join(name))
            .with_context(|| format!("cannot write {}", dir.join(name).display()))?;
    }

    let mut wheels = Panel::new("Wheel-motor speeds", "motor [rpm]");
    let mut slips = Panel::new("Tire slip ratio", "slip [-]");
    for (i, w) in WHEEL_NAMES.iter().enumerate() {
        let (x, y) = &curves[Ch::Wheel0Rpm as usize + i];
        wheels = wheels.with_series(Series::new(*w, x.clone(), y.clone()));
        let (x, y) = &curves[SLIP0 + i];
        slips = slips.with_series(Series::new(*w, x.clone(), y.clone()));
    }
    let wheel_fig = fig(&title).with_panel(wheels).with_panel(slips);
    write_svg(&wheel_fig, &dir.join("wheels.svg")).context("cannot write wheels.svg")?;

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
            write_svg(&f, &dir.join("steady.svg")).context("cannot write steady.svg")?;
        }
    }
    Ok(())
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
