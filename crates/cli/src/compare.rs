//! `wheel-loader compare`: run one scenario in several modes and write one
//! table (markdown and JSON) and overlaid SVG plots, so modes are judged on
//! the same terrain, setpoints and parameters.

use crate::simulate::{execute, setup_with, summary};
use anyhow::{Context, Result};
use serde::Serialize;
use std::fs;
use std::path::PathBuf;
use wl_analysis::plot::{write_svg, Figure, LineStyle, Panel, Series};
use wl_model::units::{mps_to_kmh, pa_to_bar, rad_s_to_rpm};
use wl_sim::{Sample, Summary, Trace};

/// Arguments of `compare`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario YAML.
    pub scenario: PathBuf,
    /// Modes to run, comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "open_loop,feedback,feedback_ff,predictive"
    )]
    pub modes: Vec<crate::args::ModeArg>,
    #[command(flatten)]
    pub machine: crate::args::Machine,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
}

/// One mode's row of the comparison.
#[derive(Debug, Serialize)]
pub struct Row {
    /// Mode.
    pub mode: String,
    /// Largest setpoint − speed while on a sloped segment (the entry dip).
    pub max_dip_on_grades_kmh: Option<f64>,
    /// Mean |error| over the sloped segments.
    pub mean_abs_error_on_grades_kmh: Option<f64>,
    /// Largest speed above the setpoint after leaving a sloped segment.
    pub max_exit_overshoot_percent: Option<f64>,
    /// Time on each sloped segment.
    pub traverse_s: Vec<Option<f64>>,
    /// Lowest speed on a sloped segment.
    pub min_speed_on_grades_kmh: Option<f64>,
    /// Mean |error| over the whole run.
    pub mean_abs_error_kmh: f64,
    /// Highest differential pressure.
    pub peak_dp_bar: f64,
    /// Lowest engine speed.
    pub engine_rpm_min: f64,
    /// Time the stroke command sat at its limit.
    pub stroke_saturated_s: f64,
    /// Energy delivered by the engine.
    pub engine_energy_mj: f64,
    /// Fuel burnt over the run (BSFC map).
    pub fuel_g: f64,
    /// The engine stalled.
    pub engine_stalled: bool,
}

fn row(mode: &str, scn: &wl_sim::Scenario, s: &Summary, trace: &Trace) -> Row {
    let grades: Vec<_> = s
        .segments
        .iter()
        .filter(|g| g.slope_deg.abs() > 1e-9)
        .collect();
    let fold = |f: &dyn Fn(&wl_sim::metrics::SegmentMetric) -> Option<f64>, max: bool| {
        grades
            .iter()
            .filter_map(|g| f(g))
            .reduce(if max { f64::max } else { f64::min })
    };
    let on_grades = wl_sim::metrics::grade_metrics(scn, trace);
    let all: Vec<f64> = trace
        .samples
        .iter()
        .map(|x| mps_to_kmh((x.setpoint_mps - x.state.speed_mps).abs()))
        .collect();
    Row {
        mode: mode.into(),
        max_dip_on_grades_kmh: on_grades.max_dip_kmh,
        mean_abs_error_on_grades_kmh: on_grades.mean_abs_error_kmh,
        max_exit_overshoot_percent: fold(&|g| g.exit_overshoot_percent, true),
        traverse_s: grades.iter().map(|g| g.traverse_s).collect(),
        min_speed_on_grades_kmh: fold(&|g| g.min_speed_kmh, false),
        mean_abs_error_kmh: all.iter().sum::<f64>() / all.len().max(1) as f64,
        peak_dp_bar: s.peak_dp_bar,
        engine_rpm_min: s.engine_rpm_min,
        stroke_saturated_s: s.stroke_saturated_s,
        engine_energy_mj: s.engine_energy_mj,
        fuel_g: s.fuel_g,
        engine_stalled: s.engine_stalled,
    }
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.digits$}"))
}

/// The comparison as a markdown table.
pub fn markdown(scenario: &str, rows: &[Row]) -> String {
    let mut s = format!(
        "Scenario `{scenario}`\n\n| mode | max dip on grades [km/h] | mean \\|error\\| on grades [km/h] | exit overshoot [%] | traverse [s] | min speed on grades [km/h] | mean \\|error\\| [km/h] | peak Δp [bar] | min engine [rpm] | stroke saturated [s] | engine energy [MJ] | fuel [g] | stalled |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
    );
    for r in rows {
        let trav: Vec<String> = r.traverse_s.iter().map(|t| cell(*t, 1)).collect();
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.3} | {:.0} | {:.0} | {:.1} | {:.3} | {:.1} | {} |\n",
            r.mode,
            cell(r.max_dip_on_grades_kmh, 2),
            cell(r.mean_abs_error_on_grades_kmh, 3),
            cell(r.max_exit_overshoot_percent, 1),
            if trav.is_empty() {
                "–".into()
            } else {
                trav.join(", ")
            },
            cell(r.min_speed_on_grades_kmh, 2),
            r.mean_abs_error_kmh,
            r.peak_dp_bar,
            r.engine_rpm_min,
            r.stroke_saturated_s,
            r.engine_energy_mj,
            r.fuel_g,
            if r.engine_stalled { "yes" } else { "no" },
        ));
    }
    s
}

/// `wheel-loader compare`.
pub fn run(a: &Args) -> Result<()> {
    fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let mut rows = Vec::new();
    let mut runs = Vec::new();
    let mut name = String::new();
    let m = &a.machine;
    for mode in a.modes.iter().map(|m| m.0) {
        let s = setup_with(&a.scenario, &m.params, &m.overlay, m.model(), Some(mode))?;
        let trace = execute(&s, &mut |_| {})?;
        let sum = summary(&s, &trace);
        rows.push(row(mode.name(), &s.scenario, &sum, &trace));
        name = s.scenario.name.clone();
        runs.push((mode.name(), trace, sum));
    }
    let table = markdown(&name, &rows);
    fs::write(a.out.join("compare.md"), &table)?;
    fs::write(
        a.out.join("compare.json"),
        serde_json::to_string_pretty(&rows)? + "\n",
    )?;

    let over = |title: &str, unit: &str, f: &dyn Fn(&Sample) -> f64| {
        let mut p = Panel::new(title, unit);
        for (mode, trace, _) in &runs {
            let x = trace.samples.iter().map(|s| s.state.t_s).collect();
            p = p.with_series(Series::new(*mode, x, trace.samples.iter().map(f).collect()));
        }
        p
    };
    let mut speed = over("Machine speed", "speed [km/h]", &|s| {
        mps_to_kmh(s.state.speed_mps)
    });
    if let Some((_, t, _)) = runs.first() {
        speed = speed.with_series(
            Series::new(
                "setpoint",
                t.samples.iter().map(|s| s.state.t_s).collect(),
                t.samples
                    .iter()
                    .map(|s| mps_to_kmh(s.setpoint_mps))
                    .collect(),
            )
            .with_style(LineStyle::Dashed),
        );
    }
    let mut fig = Figure::new(format!("{name}: modes compared"), "time [s]")
        .with_panel(speed)
        .with_panel(over("Differential pressure", "Δp [bar]", &|s| {
            pa_to_bar(s.state.dp_pa())
        }))
        .with_panel(over("Pump stroke command", "stroke [%]", &|s| {
            100.0 * s.input.stroke_cmd
        }))
        .with_panel(over("Engine speed", "engine [rpm]", &|s| {
            rad_s_to_rpm(s.state.engine_speed_rad_s)
        }));
    if let Some((_, _, s)) = runs.first() {
        for g in s.segments.iter().filter(|g| g.slope_deg.abs() > 1e-9) {
            if let Some(e) = g.entry_s {
                fig = fig.with_shade(
                    e,
                    g.exit_s.unwrap_or(s.duration_s),
                    format!("{} {:.0}° (first mode)", g.name, g.slope_deg),
                );
            }
        }
    }
    write_svg(&fig, &a.out.join("compare.svg"))?;
    print!("{table}");
    eprintln!(
        "comparison written to {} (compare.md, compare.json, compare.svg)",
        a.out.display()
    );
    Ok(())
}
