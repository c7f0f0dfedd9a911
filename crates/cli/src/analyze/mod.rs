//! `wheel-loader analyze`: per gain region, the controller's zeros beside
//! the thesis's, and the closed loop (poles, margins, overshoot, 2 %
//! settling) around two plants: (a) the thesis's own linear plant, recovered
//! from its published closed-loop poles (`wl_analysis::thesis_plant`), and
//! (b) this project's plant, linearised about a steady point; beside the
//! thesis's figures (config/thesis_reference.yaml), as JSON, markdown tables
//! and SVG figures.

mod report;
mod thesis;

use report::{display, markdown};
use thesis::{fmt_c, max_distance};
pub(crate) use thesis::{parse_all, Reference};

use anyhow::{Context, Result};
use nalgebra::Complex;
use serde::Serialize;
use std::fs;
use std::path::PathBuf;
use wl_analysis::linear::{self, ClosedLoop, DiscretePid, StepMetrics};
use wl_analysis::plot::{
    write_bode_svg, write_svg, Bode, BodeCurve, Figure, LineStyle, Margin, Panel, Series,
};
use wl_analysis::thesis_plant::{self, ContinuousPid, RecoveredPlant};
use wl_control::optimizer;
use wl_control::{MachineFacts, OptimizerState};
use wl_model::units::{mps_to_kmh, pa_to_bar, rad_s_to_rpm};
use wl_params::{MachineConfig, REGION_NAMES};

/// Arguments of `analyze`.
#[derive(clap::Args)]
pub struct Args {
    /// ROS 2 parameter file.
    #[arg(long, default_value = "config/iha_machine.yaml")]
    pub params: PathBuf,
    /// Parameter files whose values override `--params` (repeatable; later
    /// wins), e.g. config/tuned/…; the thesis's plant is recovered with the
    /// gains of `--params` alone, which are the thesis's.
    #[arg(long)]
    pub overlay: Vec<PathBuf>,
    /// The thesis's reported results, for comparison.
    #[arg(long, default_value = "config/thesis_reference.yaml")]
    pub reference: PathBuf,
    /// Vehicle model to linearise (default: the parameter file's).
    #[arg(long)]
    pub model: Option<crate::args::ModelArg>,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
}

/// The thesis's plant (a) in one region.
#[derive(Debug, Serialize)]
struct ThesisPlantResult {
    /// `G(s) = k / (s² + a1 s + a0)`, km/h per unit stroke.
    k: f64,
    a1: f64,
    a0: f64,
    dc_gain_kmh_per_stroke: f64,
    natural_frequency_rad_s: f64,
    damping_ratio: f64,
    plant_poles: Vec<String>,
    /// Relative mismatch of the s² coefficient: how well four poles fit a PID around a two-state plant.
    consistency: f64,
    /// C G/(1 + C G) of the recovered plant (C on the error, continuous, as the thesis's).
    closed_loop_poles: Vec<String>,
    step: StepMetrics,
    /// The closed loop with the thesis's published poles as they stand.
    step_of_published_poles: StepMetrics,
    margins: linear::Margins,
    /// The implemented controller (discrete, 10 ms, derivative on the error) around it.
    implemented_closed_loop_poles: Vec<String>,
    implemented_step: StepMetrics,
    implemented_margins: linear::Margins,
}

#[derive(Debug, Serialize)]
struct RegionResult {
    region: String,
    /// Zeros of the configured controller C(s) and of the thesis's closed loop.
    controller_zeros: Vec<String>,
    thesis_zeros: Vec<String>,
    zeros_max_error: f64,
    thesis_plant: ThesisPlantResult,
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
}

/// Step horizon: long enough for the slowest pole to decay below 0.1 % of
/// the 2 % band (`ln(20)·… / |Re p|`), at most `cap_s`.
fn horizon_s(poles: &[Complex<f64>], cap_s: f64) -> f64 {
    let slowest = poles
        .iter()
        .map(|p| -p.re)
        .filter(|r| *r > 0.0)
        .fold(f64::INFINITY, f64::min);
    if slowest.is_finite() {
        (12.0 / slowest).clamp(5.0, cap_s)
    } else {
        cap_s
    }
}

/// Response of `g` in closed loop with the implemented discrete PID.
fn implemented_loop(
    held: &linear::LinearPlant,
    pid: &DiscretePid,
    w: &[f64],
) -> (linear::Margins, Vec<Complex<f64>>, Vec<f64>, Vec<f64>) {
    let l: Vec<_> = w
        .iter()
        .map(|&wk| pid.feedback(wk) * held.response(wk))
        .collect();
    let cl = ClosedLoop::new(held, pid);
    let poles = cl.poles();
    let (t, y) = cl.step_response(horizon_s(&poles, 60.0));
    (linear::margins(w, &l), poles, t, y)
}

/// `wheel-loader analyze`.
pub fn run(a: &Args) -> Result<()> {
    let base = MachineConfig::load(&a.params)?;
    let mut c = MachineConfig::load_with(&a.params, &a.overlay)?;
    if let Some(m) = a.model {
        c.plant.plant.model = m.0;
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
    let mut thesis_panel = Panel::new(
        "(a) the thesis's plant, recovered from its poles: its loop C·G/(1 + C·G)",
        "speed / reference [-]",
    );
    let mut step_panel = Panel::new(
        "(b) this project's plant, linearised, with the implemented discrete PID",
        "speed / reference [-]",
    );

    for (i, region) in c.cruise.params.regions.iter().enumerate() {
        let name = REGION_NAMES[i];
        let thesis = reference.closed_loop_step.iter().find(|s| s.region == name);
        let g_si = c.cruise.params.gains(i);
        // Zeros do not depend on the error's unit: C in m/s is C in km/h times 3.6.
        let zeros = ContinuousPid {
            kp: g_si.kp_per_mps,
            ki: g_si.ki_per_m,
            kd: g_si.kd_s2_per_m,
            tf_s: g_si.tf_s,
        }
        .zeros();
        let thesis_zeros = thesis.map(|s| parse_all(&s.zeros)).transpose()?;
        let thesis_poles = thesis.map(|s| parse_all(&s.poles)).transpose()?;

        // (a) The thesis's plant, from its poles under Table 4 read as the thesis wrote it.
        let t4 = base
            .cruise
            .params
            .regions
            .get(i)
            .with_context(|| format!("{}: no region {name}", a.params.display()))?
            .gains;
        let thesis_pid = ContinuousPid {
            kp: t4.kp,
            ki: t4.ti,
            kd: t4.td,
            tf_s: t4.tf_s,
        };
        let published = thesis_poles
            .clone()
            .with_context(|| format!("{}: no poles for {name}", a.reference.display()))?;
        let rec: RecoveredPlant = thesis_plant::recover(&thesis_pid, &published)
            .with_context(|| format!("region {name}"))?;
        let (num, den) = rec.closed_loop(&thesis_pid);
        let cl_poles = thesis_plant::roots(&den);
        let (tt, ty) = thesis_plant::continuous_step(&num, &den, horizon_s(&cl_poles, 60.0), 1e-3);
        let thesis_step = linear::step_metrics(&tt, &ty);
        let mut pub_den: Vec<f64> = thesis_plant::poly_from_roots(&published);
        pub_den.iter_mut().for_each(|v| *v *= thesis_pid.tf_s);
        let (pt, py) =
            thesis_plant::continuous_step(&num, &pub_den, horizon_s(&published, 60.0), 1e-3);
        let step_of_published_poles = linear::step_metrics(&pt, &py);
        let thesis_l: Vec<_> = w
            .iter()
            .map(|&wk| thesis_pid.response(wk) * rec.response(wk))
            .collect();
        // The implemented controller (configured gains, SI) around the same plant in m/s.
        let pid = DiscretePid {
            gains: g_si,
            ts_s: ts,
        };
        let sampled = rec.sampled(ts, 1.0 / 3.6);
        let (im_margins, im_poles, it, iy) = implemented_loop(&sampled, &pid, &w);
        let implemented_step = linear::step_metrics(&it, &iy);
        thesis_panel = thesis_panel.with_series(Series::new(name, tt, ty));

        // (b) This project's plant at the region's centre speed.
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
        let g: Vec<_> = w.iter().map(|&wk| held.response(wk)).collect();
        let (margins, poles, t, y) = implemented_loop(&held, &pid, &w);
        let l: Vec<_> = w
            .iter()
            .map(|&wk| pid.feedback(wk) * held.response(wk))
            .collect();
        let step = linear::step_metrics(&t, &y);
        step_panel = step_panel.with_series(Series::new(
            format!("{name} ({:.1} km/h)", mps_to_kmh(v)),
            t,
            y,
        ));

        let db = |v: &[Complex<f64>]| {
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
        .with_curve(BodeCurve {
            label: "L thesis's loop".into(),
            freq_rad_s: w.clone(),
            mag_db: db(&thesis_l),
            phase_deg: linear::unwrapped_phase_deg(&thesis_l),
        })
        .with_margin(Margin {
            label: "L loop".into(),
            gain_margin_db: margins.gain_margin_db,
            phase_margin_deg: margins.phase_margin_deg,
            gain_crossover_rad_s: margins.gain_crossover_rad_s,
            phase_crossover_rad_s: margins.phase_crossover_rad_s,
        });
        write_bode_svg(&bode, &a.out.join(format!("bode_{name}.svg")))?;

        let fmt = |v: &[Complex<f64>]| v.iter().map(fmt_c).collect::<Vec<_>>();
        results.push(RegionResult {
            region: name.into(),
            controller_zeros: fmt(&zeros),
            thesis_zeros: thesis.map(|s| s.zeros.clone()).unwrap_or_default(),
            zeros_max_error: thesis_zeros.map_or(f64::NAN, |z| max_distance(&zeros, &z)),
            thesis_plant: ThesisPlantResult {
                k: rec.k,
                a1: rec.a1,
                a0: rec.a0,
                dc_gain_kmh_per_stroke: rec.dc_gain(),
                natural_frequency_rad_s: rec.natural_frequency_rad_s(),
                damping_ratio: rec.damping_ratio(),
                plant_poles: fmt(&rec.poles()),
                consistency: rec.consistency,
                closed_loop_poles: fmt(&cl_poles),
                step: thesis_step,
                step_of_published_poles,
                margins: linear::margins(&w, &thesis_l),
                implemented_closed_loop_poles: fmt(&im_poles),
                implemented_step,
                implemented_margins: im_margins,
            },
            motor_speed_rpm: rad_s_to_rpm(n),
            speed_kmh: mps_to_kmh(v),
            engine_rpm: rad_s_to_rpm(op.state.engine_speed_rad_s),
            stroke: op.input.stroke_cmd,
            dp_bar: pa_to_bar(op.state.dp_pa()),
            plant_dc_gain_kmh_per_stroke: mps_to_kmh(plant.dc_gain()),
            plant_poles: plant.poles().iter().take(6).map(fmt_c).collect(),
            margins,
            closed_loop_poles: poles.iter().take(6).map(fmt_c).collect(),
            step,
            ff_stroke_per_deg: inverse.pitch_stroke(
                v,
                op.state.engine_speed_rad_s,
                10f64.to_radians(),
            ) / 10.0,
            thesis_step: thesis.map(|s| (s.overshoot_percent, s.settling_time_2pct_s)),
            thesis_poles: thesis.map(|s| s.poles.clone()).unwrap_or_default(),
        });
    }
    let reference_line =
        || Series::new("reference", vec![0.0, 10.0], vec![1.0, 1.0]).with_style(LineStyle::Dashed);
    step_fig = step_fig
        .with_panel(thesis_panel.with_series(reference_line()))
        .with_panel(step_panel.with_series(reference_line()));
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
