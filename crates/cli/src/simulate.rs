//! `wheel-loader simulate`: scenario file + parameter file → trace.csv,
//! summary.json and SVG plots.

use anyhow::{bail, Context, Result};
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use wl_model::VehicleModel;
use wl_params::MachineConfig;
use wl_sim::{Mode, Scenario, Stack, Summary, Timing, Trace};

/// Arguments of `simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario YAML (see config/scenarios/).
    pub scenario: PathBuf,
    /// ROS 2 parameter file with the machine and every node's settings.
    #[arg(long, default_value = "config/iha_machine.yaml")]
    pub params: PathBuf,
    /// Further parameter files whose values override `--params` (repeatable;
    /// later wins), e.g. the variants in config/appendix_c/.
    #[arg(long)]
    pub overlay: Vec<PathBuf>,
    /// Vehicle model, overriding the scenario and the parameter file.
    #[arg(long, value_parser = ["simplified", "elaborated"])]
    pub model: Option<String>,
    /// Drive mode, overriding the scenario.
    #[arg(long, value_parser = ["fixed", "open_loop", "feedback", "feedback_ff", "predictive"])]
    pub mode: Option<String>,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Take the operator's speed from the `/cmd_vel` of a rosbag2 bag (e.g.
    /// one `ros2 bag record -a` made) instead of the scenario's profile,
    /// placed on the simulated time by the bag's `/clock` (see
    /// `launch --cmd-vel-bag`, which replays it through the node set).
    #[arg(long, value_name = "BAG")]
    pub cmd_vel_bag: Option<PathBuf>,
}

/// Everything a run needs, resolved from files and overrides.
pub struct Setup {
    /// The scenario.
    pub scenario: Scenario,
    /// All parameters.
    pub config: MachineConfig,
    /// Mode in force.
    pub mode: Mode,
}

/// Reads the scenario and parameters and applies the overrides.
pub fn setup(
    scenario: &Path,
    params: &Path,
    model: Option<&str>,
    mode: Option<&str>,
) -> Result<Setup> {
    setup_with(scenario, params, &[], model, mode)
}

/// [`setup`] with parameter overlays on top of `params`.
pub fn setup_with(
    scenario: &Path,
    params: &Path,
    overlays: &[PathBuf],
    model: Option<&str>,
    mode: Option<&str>,
) -> Result<Setup> {
    let text = fs::read_to_string(scenario)
        .with_context(|| format!("cannot read scenario {}", scenario.display()))?;
    let scenario_v = Scenario::parse(&text, &scenario.display().to_string())?;
    let mut config = MachineConfig::load_with(params, overlays)?;
    let model = match model {
        Some("simplified") => Some(VehicleModel::Simplified),
        Some(_) => Some(VehicleModel::Elaborated),
        None => scenario_v.model,
    };
    if let Some(m) = model {
        config.plant.plant.model = m;
    }
    let mode = match mode {
        Some(m) => Mode::from_name(m).with_context(|| format!("unknown mode {m}"))?,
        None => scenario_v.mode,
    };
    if mode != Mode::Fixed && (config.optimizer.period_s - config.cruise.period_s).abs() > 1e-12 {
        bail!(
            "{}: power_optimizer.period_s and cruise_controller.period_s must be equal",
            params.display()
        );
    }
    Ok(Setup {
        scenario: scenario_v,
        config,
        mode,
    })
}

impl Setup {
    /// Replaces the scenario's setpoint profile by a bag's `/cmd_vel`.
    pub fn replay_cmd_vel(&mut self, bag: &Path) -> Result<crate::replay::Replay> {
        if self.mode == Mode::Fixed {
            bail!("--cmd-vel-bag needs a controller mode, not `fixed`");
        }
        let c = &self.config;
        let r = crate::replay::Replay::from_bag(bag, c.plant.step_s, c.cruise.period_s)?;
        self.scenario.setpoint_mps = r.speed_profile();
        eprintln!(
            "{}: {} {} messages from {}, placed by {}; {} setpoint changes",
            self.scenario.name,
            r.messages,
            wl_msgs::topics::CMD_VEL.name,
            bag.display(),
            if r.clocked {
                "its /clock"
            } else {
                "their log times (no /clock in the bag)"
            },
            self.scenario.setpoint_mps.change_times().count()
        );
        Ok(r)
    }
}

/// Runs a resolved setup; `progress` sees the finished fraction.
pub fn execute(s: &Setup, progress: &mut dyn FnMut(f64)) -> Result<Trace> {
    let c = &s.config;
    let stack = Stack {
        plant: &c.plant.plant,
        optimizer: &c.optimizer.params,
        cruise: &c.cruise.params,
        timing: Timing {
            step_s: c.plant.step_s,
            control_period_s: c.cruise.period_s,
        },
    };
    Ok(wl_sim::simulate(&s.scenario, &stack, s.mode, progress)?)
}

/// The summary of a run of `s`.
pub fn summary(s: &Setup, trace: &Trace) -> Summary {
    let model = match s.config.plant.plant.model {
        VehicleModel::Simplified => "simplified",
        VehicleModel::Elaborated => "elaborated",
    };
    wl_sim::summarize(&s.scenario, trace, s.mode.name(), model)
}

/// Writes trace.csv, summary.json and the plots into `out`.
pub fn write_outputs(s: &Setup, trace: &Trace, summary: &Summary, out: &Path) -> Result<()> {
    fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let csv = out.join("trace.csv");
    let f = fs::File::create(&csv).with_context(|| format!("cannot create {}", csv.display()))?;
    wl_sim::trace::write_csv(trace, &mut BufWriter::new(f))
        .with_context(|| format!("cannot write {}", csv.display()))?;
    let json = out.join("summary.json");
    fs::write(&json, serde_json::to_string_pretty(summary)? + "\n")
        .with_context(|| format!("cannot write {}", json.display()))?;
    crate::plots::write_run_plots(&s.scenario, trace, summary, out)?;
    Ok(())
}

/// `wheel-loader simulate`.
pub fn run(a: &Args) -> Result<()> {
    let mut s = setup_with(
        &a.scenario,
        &a.params,
        &a.overlay,
        a.model.as_deref(),
        a.mode.as_deref(),
    )?;
    if let Some(bag) = &a.cmd_vel_bag {
        if s.replay_cmd_vel(bag)?.steers() {
            eprintln!(
                "note: the bag steers (angular.z); the batch simulator replays the speed only"
            );
        }
    }
    let started = std::time::Instant::now();
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:40}] {percent:>3}% sim {msg} eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(s.scenario.name.clone());
    if a.quiet {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let duration = s.scenario.duration_s;
    let trace = execute(&s, &mut |f| {
        // Only show the bar once a run has taken over a second.
        if started.elapsed().as_secs_f64() > 1.0 {
            bar.set_position((f * 1000.0) as u64);
            bar.set_message(format!("{:.0}/{duration:.0} s", f * duration));
        }
    })?;
    bar.finish_and_clear();
    let summary = summary(&s, &trace);
    write_outputs(&s, &trace, &summary, &a.out)?;
    eprintln!(
        "{}: {} s simulated ({}, {}) in {:.2} s; outputs in {} (trace.csv, summary.json, plots/*.svg)",
        s.scenario.name,
        duration,
        summary.model,
        summary.mode,
        started.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}
