//! The run's SVG figures, laid out like the thesis's figures 36-37 and 41-45.

use anyhow::{Context, Result};
use std::path::Path;
use wl_analysis::plot::{write_svg, Figure, LineStyle, Panel, Series};
use wl_model::units::{mps_to_kmh, pa_to_bar, rad_s_to_rpm, rad_to_deg};
use wl_model::WHEEL_NAMES;
use wl_sim::{FaultKind, Sample, Scenario, Summary, Trace};

fn series(label: &str, trace: &Trace, f: impl Fn(&Sample) -> f64) -> Series {
    let x = trace.samples.iter().map(|s| s.state.t_s).collect();
    let y = trace.samples.iter().map(f).collect();
    Series::new(label, x, y)
}

fn speed_panel(trace: &Trace) -> Panel {
    Panel::new("Machine speed", "speed [km/h]")
        .with_series(
            series("setpoint", trace, |s| mps_to_kmh(s.setpoint_mps)).with_style(LineStyle::Dashed),
        )
        .with_series(series("speed", trace, |s| mps_to_kmh(s.state.speed_mps)))
}

fn pressure_panel(trace: &Trace) -> Panel {
    Panel::new("Differential pressure across the pump", "Δp [bar]").with_series(series(
        "Δp",
        trace,
        |s| pa_to_bar(s.state.dp_pa()),
    ))
}

fn stroke_panel(trace: &Trace, controlled: bool) -> Panel {
    let mut p = Panel::new("Pump displacement setting", "stroke [%]")
        .with_series(
            series("command", trace, |s| 100.0 * s.input.stroke_cmd).with_style(LineStyle::Dashed),
        )
        .with_series(series("swash plate", trace, |s| 100.0 * s.state.stroke));
    if controlled {
        p = p.with_series(
            series("optimiser (open loop)", trace, |s| {
                100.0 * s.command.terms.open_loop_stroke
            })
            .with_style(LineStyle::Dotted),
        );
    }
    p
}

fn engine_panel(trace: &Trace) -> Panel {
    Panel::new("Diesel engine speed", "engine [rpm]")
        .with_series(
            series("setpoint", trace, |s| {
                rad_s_to_rpm(s.input.engine_speed_cmd_rad_s)
            })
            .with_style(LineStyle::Dashed),
        )
        .with_series(series("engine", trace, |s| {
            rad_s_to_rpm(s.state.engine_speed_rad_s)
        }))
}

/// The injected fault windows as the trace recorded them (`faults_injected`):
/// (start, end, kind) of each run of samples with the kind's bit set.
fn fault_windows(trace: &Trace) -> Vec<(f64, f64, FaultKind)> {
    let mut out = Vec::new();
    for k in FaultKind::ALL {
        let mut from: Option<f64> = None;
        for s in &trace.samples {
            match (s.faults_injected.has(k), from) {
                (true, None) => from = Some(s.state.t_s),
                (false, Some(a)) => {
                    out.push((a, s.state.t_s, k));
                    from = None;
                }
                _ => {}
            }
        }
        if let (Some(a), Some(last)) = (from, trace.samples.last()) {
            out.push((a, last.state.t_s, k));
        }
    }
    out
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

/// Writes `out/plots/*.svg` for one run.
pub fn write_run_plots(scn: &Scenario, trace: &Trace, summary: &Summary, out: &Path) -> Result<()> {
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let controlled = summary.mode != "fixed";
    let title = format!(
        "{}: {} ({} model, {})",
        scn.name, scn.description, summary.model, summary.mode
    );
    let end = scn.duration_s;
    let faults = fault_windows(trace);
    let fig = |t: &str| shaded(Figure::new(t, "time [s]"), summary, &faults, end);

    let overview = fig(&title)
        .with_panel(speed_panel(trace))
        .with_panel(pressure_panel(trace))
        .with_panel(stroke_panel(trace, controlled))
        .with_panel(engine_panel(trace))
        .with_panel(
            Panel::new("Terrain pitch under the machine", "pitch [deg]").with_series(series(
                "pitch",
                trace,
                |s| rad_to_deg(s.input.pitch_rad),
            )),
        );
    let singles = [
        ("overview.svg", overview),
        ("speed.svg", fig(&title).with_panel(speed_panel(trace))),
        (
            "pressure.svg",
            fig(&title).with_panel(pressure_panel(trace)),
        ),
        (
            "stroke.svg",
            fig(&title).with_panel(stroke_panel(trace, controlled)),
        ),
        ("engine.svg", fig(&title).with_panel(engine_panel(trace))),
    ];
    for (name, f) in singles {
        write_svg(&f, &dir.join(name))
            .with_context(|| format!("cannot write {}", dir.join(name).display()))?;
    }

    let mut wheels = Panel::new("Wheel-motor speeds", "motor [rpm]");
    let mut slips = Panel::new("Tire slip ratio", "slip [-]");
    for (i, w) in WHEEL_NAMES.iter().enumerate() {
        wheels = wheels.with_series(series(w, trace, |s| {
            rad_s_to_rpm(s.state.wheel_speed_rad_s[i])
        }));
        slips = slips.with_series(series(w, trace, |s| s.out.slip[i].clamp(-2.0, 2.0)));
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
