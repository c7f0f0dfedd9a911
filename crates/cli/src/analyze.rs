//! `wheel-loader analyze`: linearise the drive about a steady point in each
//! gain region and write the loop's margins, closed-loop poles and step
//! metrics beside the thesis's (config/thesis_reference.yaml), as JSON, a
//! markdown table and SVG figures.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::fs;
use std::path::{Path, PathBuf};
use wl_analysis::linear::{self, ClosedLoop, DiscretePid, StepMetrics};
use wl_analysis::plot::{
    write_bode_svg, write_svg, Bode, BodeCurve, Figure, LineStyle, Margin, Panel, Series,
};
use wl_control::optimizer;
use wl_control::{MachineFacts, OptimizerState};
use wl_model::units::{mps_to_kmh, pa_to_bar, rad_s_to_rpm};
use wl_model::VehicleModel;
use wl_params::{MachineConfig, REGION_NAMES};

/// Arguments of `analyze`.
#[derive(clap::Args)]
pub struct Args {
    /// ROS 2 parameter file.
    #[arg(long, default_value = "config/iha_machine.yaml")]
    pub params: PathBuf,
    /// The thesis's reported results, for comparison.
    #[arg(long, default_value = "config/thesis_reference.yaml")]
    pub reference: PathBuf,
    /// Vehicle model to linearise (default: the parameter file's).
    #[arg(long, value_parser = ["simplified", "elaborated"])]
    pub model: Option<String>,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Deserialize)]
struct ThesisStep {
    region: String,
    overshoot_percent: f64,
    settling_time_2pct_s: f64,
    poles: Vec<String>,
    zeros: Vec<String>,
}

#[derive(Debug, Deserialize)]
struct Reference {
    closed_loop_step: Vec<ThesisStep>,
}

/// A complex number as `re ± im i`, the thesis's notation.
fn fmt_c(c: &nalgebra::Complex<f64>) -> String {
    if c.im.abs() < 1e-9 {
        format!("{:.4}", c.re)
    } else {
        format!("{:.4}{:+.4}i", c.re, c.im)
    }
}

#[derive(Debug, Serialize)]
struct RegionResult {
    region: String,
    motor_speed_rpm: f64,
    speed_kmh: f64,
    engine_rpm: f64,
    stroke: f64,
    dp_bar: f64,
    plant_dc_gain_kmh_per_stroke: f64,
    plant_poles: Vec<String>,
    margins: linear::Margins,
    closed_loop_poles: Vec<String>,
    step: StepMetrics,
    /// Feed-forward constant the model inverse gives here, 0 → 10° (for `ff_stroke_per_deg`).
    ff_stroke_per_deg: f64,
    thesis_step: Option<(f64, f64)>,
    thesis_poles: Vec<String>,
    thesis_zeros: Vec<String>,
}

/// `wheel-loader analyze`.
pub fn run(a: &Args) -> Result<()> {
    let mut c = MachineConfig::load(&a.params)?;
    match a.model.as_deref() {
        Some("simplified") => c.plant.plant.model = VehicleModel::Simplified,
        Some(_) => c.plant.plant.model = VehicleModel::Elaborated,
        None => {}
    }
    let text = fs::read_to_string(&a.reference)
        .with_context(|| format!("cannot read {}", a.reference.display()))?;
    let reference: Reference = serde_saphyr::from_str(&text)
        .with_context(|| format!("{}: not a thesis reference file", a.reference.display()))?;
    fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;

    let p = &c.plant.plant;
    let dt = c.plant.step_s;
    let ts = c.cruise.period_s;
    let hold = (ts / dt).round().max(1.0) as usize;
    let facts = MachineFacts::from_plant(p);
    let inverse = wl_control::SteadyInverse::new(p);
    let w = linear::logspace(0.01, 0.95 * std::f64::consts::PI / ts, 600);
    let mut results = Vec::new();
    let mut step_fig = Figure::new(
        "Closed-loop response to a unit speed-reference step, per gain region",
        "time [s]",
    );
    let mut step_panel = Panel::new(
        "Linearised closed loop (thesis section 3.3)",
        "speed / reference [-]",
    );

    for (i, region) in c.cruise.params.regions.iter().enumerate() {
        let name = REGION_NAMES[i];
        let n = 0.5 * (region.lo_rad_s + region.hi_rad_s);
        let v = n * p.vehicle.wheel_radius_m;
        // Engine speed the optimiser picks for this speed on level ground.
        let (_, opt) = optimizer::step(
            &c.optimizer.params,
            &facts,
            &OptimizerState::default(),
            v,
            0.0,
            f64::NAN,
        );
        let op = linear::equilibrium(p, v, opt.engine_speed_rad_s, dt).with_context(|| {
            format!(
                "region {name}: {:.1} km/h is out of reach at full stroke",
                mps_to_kmh(v)
            )
        })?;
        let plant = linear::linearize(p, &op, dt);
        let held = plant.held(hold);
        let pid = DiscretePid {
            gains: region.gains,
            ts_s: ts,
        };
        let l: Vec<_> = w
            .iter()
            .map(|&wk| pid.feedback(wk) * held.response(wk))
            .collect();
        let g: Vec<_> = w.iter().map(|&wk| held.response(wk)).collect();
        let margins = linear::margins(&w, &l);
        let cl = ClosedLoop::new(&held, &pid);
        let (t, y) = cl.step_response(10.0);
        let step = linear::step_metrics(&t, &y);
        step_panel = step_panel.with_series(Series::new(
            format!("{name} ({:.1} km/h)", mps_to_kmh(v)),
            t,
            y,
        ));

        let db = |v: &[nalgebra::Complex<f64>]| {
            v.iter()
                .map(|z| 20.0 * z.norm().log10())
                .collect::<Vec<_>>()
        };
        let bode = Bode::new(format!(
            "Region {name}: stroke → speed G and loop L = K·G at {:.1} km/h, {:.0} rpm",
            mps_to_kmh(v),
            rad_s_to_rpm(opt.engine_speed_rad_s)
        ))
        .with_curve(BodeCurve {
            label: "G plant".into(),
            freq_rad_s: w.clone(),
            mag_db: db(&g),
            phase_deg: linear::unwrapped_phase_deg(&g),
        })
        .with_curve(BodeCurve {
            label: "L loop".into(),
            freq_rad_s: w.clone(),
            mag_db: db(&l),
            phase_deg: linear::unwrapped_phase_deg(&l),
        })
        .with_margin(Margin {
            label: "L loop".into(),
            gain_margin_db: margins.gain_margin_db,
            phase_margin_deg: margins.phase_margin_deg,
            gain_crossover_rad_s: margins.gain_crossover_rad_s,
            phase_crossover_rad_s: margins.phase_crossover_rad_s,
        });
        write_bode_svg(&bode, &a.out.join(format!("bode_{name}.svg")))?;

        let thesis = reference.closed_loop_step.iter().find(|s| s.region == name);
        results.push(RegionResult {
            region: name.into(),
            motor_speed_rpm: rad_s_to_rpm(n),
            speed_kmh: mps_to_kmh(v),
            engine_rpm: rad_s_to_rpm(op.state.engine_speed_rad_s),
            stroke: op.input.stroke_cmd,
            dp_bar: pa_to_bar(op.state.dp_pa()),
            plant_dc_gain_kmh_per_stroke: mps_to_kmh(plant.dc_gain()),
            plant_poles: plant.poles().iter().take(6).map(fmt_c).collect(),
            margins,
            closed_loop_poles: cl.poles().iter().take(6).map(fmt_c).collect(),
            step,
            ff_stroke_per_deg: inverse.pitch_stroke(
                v,
                op.state.engine_speed_rad_s,
                10f64.to_radians(),
            ) / 10.0,
            thesis_step: thesis.map(|s| (s.overshoot_percent, s.settling_time_2pct_s)),
            thesis_poles: thesis.map(|s| s.poles.clone()).unwrap_or_default(),
            thesis_zeros: thesis.map(|s| s.zeros.clone()).unwrap_or_default(),
        });
    }
    step_fig = step_fig.with_panel(step_panel.with_series(
        Series::new("reference", vec![0.0, 10.0], vec![1.0, 1.0]).with_style(LineStyle::Dashed),
    ));
    write_svg(&step_fig, &a.out.join("step.svg"))?;
    fs::write(
        a.out.join("analysis.json"),
        serde_json::to_string_pretty(&results)? + "\n",
    )?;
    let table = markdown(&results);
    fs::write(a.out.join("analysis.md"), &table)?;
    print!("{table}");
    eprintln!(
        "analysis of {} regions written to {}",
        results.len(),
        display(&a.out)
    );
    Ok(())
}

fn display(p: &Path) -> String {
    p.display().to_string()
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("–".into(), |v| format!("{v:.1}{unit}"))
}

fn markdown(rs: &[RegionResult]) -> String {
    let mut s = String::from(
        "| region | point | gain margin | phase margin (at) | overshoot: here / thesis | 2 % settling: here / thesis | dominant closed-loop poles: here / thesis | model-inverse FF |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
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
