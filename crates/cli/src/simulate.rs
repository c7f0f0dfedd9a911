//! `wheel-loader simulate`: scenario file + parameter file → trace.csv,
//! summary.json and SVG plots.

use crate::plots::RunPlots;
use anyhow::{bail, Context, Result};
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use wl_model::VehicleModel;
use wl_params::MachineConfig;
use wl_sim::trace::CsvWriter;
use wl_sim::{Mode, RunInfo, SampleSink, Scenario, Stack, Summary, SummaryBuilder, Timing, Trace};

/// Arguments of `simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario YAML (see config/scenarios/).
    pub scenario: PathBuf,
    #[command(flatten)]
    pub machine: crate::args::Machine,
    /// Drive mode, overriding the scenario.
    #[arg(long)]
    pub mode: Option<crate::args::ModeArg>,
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
    /// The machine of the bag whose `cmd_vel` is replayed: `NS/cmd_vel`
    /// (a fleet's bag, docs/machines.md); `/` reads `/cmd_vel`.
    #[arg(long, value_name = "NS", default_value = "/", requires = "cmd_vel_bag", value_parser = crate::launch::parse_namespace)]
    pub namespace: String,
    /// Threads for the run: 1 writes trace.csv and the plots in line, 2 on
    /// a second thread while the run steps on (the same bytes). Default:
    /// 2 when a second core is idle at the start, else 1.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=2))]
    pub threads: Option<u8>,
}

/// Everything a run needs, resolved from files and overrides.
pub struct ScenarioSetup {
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
    model: Option<VehicleModel>,
    mode: Option<Mode>,
) -> Result<ScenarioSetup> {
    setup_with(scenario, params, &[], model, mode)
}

/// [`setup`] with parameter overlays on top of `params`.
pub fn setup_with(
    scenario: &Path,
    params: &Path,
    overlays: &[PathBuf],
    model: Option<VehicleModel>,
    mode: Option<Mode>,
) -> Result<ScenarioSetup> {
    let text = fs::read_to_string(scenario)
        .with_context(|| format!("cannot read scenario {}", scenario.display()))?;
    let scenario_v = Scenario::parse(&text, &scenario.display().to_string())?;
    let config = MachineConfig::load_with(params, overlays)?;
    setup_from(scenario_v, config, model, mode, params)
}

/// A [`ScenarioSetup`] from a parsed scenario and parameters, with the overrides
/// (`params` names the parameter file in errors).
pub fn setup_from(
    scenario: Scenario,
    mut config: MachineConfig,
    model: Option<VehicleModel>,
    mode: Option<Mode>,
    params: &Path,
) -> Result<ScenarioSetup> {
    if let Some(m) = model.or(scenario.model) {
        config.plant.plant.model = m;
    }
    let mode = mode.unwrap_or(scenario.mode);
    if mode != Mode::Fixed && (config.optimizer.period_s - config.cruise.period_s).abs() > 1e-12 {
        bail!(
            "{}: power_optimizer.period_s and cruise_controller.period_s must be equal",
            params.display()
        );
    }
    Ok(ScenarioSetup {
        scenario,
        config,
        mode,
    })
}

impl ScenarioSetup {
    /// Replaces the scenario's setpoint profile by a bag's `/cmd_vel`.
    /// The operator's speed from `bag`'s `cmd_vel` of the machine in
    /// namespace `ns` (`/`: `/cmd_vel`).
    pub fn replay_cmd_vel(&mut self, bag: &Path, ns: &str) -> Result<crate::replay::Replay> {
        if self.mode == Mode::Fixed {
            bail!("--cmd-vel-bag needs a controller mode, not `fixed`");
        }
        let c = &self.config;
        let r = crate::replay::Replay::from_bag(bag, ns, c.plant.step_s, c.cruise.period_s)?;
        self.scenario.setpoint_mps = r.speed_profile();
        eprintln!(
            "{}: {} {} messages from {}, placed by {}; {} setpoint changes",
            self.scenario.name,
            r.messages,
            wl_msgs::topics::CMD_VEL.in_namespace(ns),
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
pub fn execute(s: &ScenarioSetup, progress: &mut dyn FnMut(f64)) -> Result<Trace> {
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
pub fn summary(s: &ScenarioSetup, trace: &Trace) -> Summary {
    wl_sim::summarize(&s.scenario, trace, s.mode.name(), model_name(s))
}

/// Writes trace.csv, summary.json and the plots of a whole trace into
/// `out` (the launcher's and bag-plot's recordings), through the same
/// sinks a streamed run uses.
pub fn write_outputs(
    s: &ScenarioSetup,
    trace: &Trace,
    summary: &Summary,
    out: &Path,
) -> Result<()> {
    let mut sinks = Outputs::create(&s.scenario, out)?;
    for x in &trace.samples {
        sinks.csv.write(x);
        sinks.plots.sample(x);
    }
    sinks.finish(summary, spare_core())
}

/// The files of a run, written while it streams: the CSV row by row and
/// the plots' decimated curves; nothing holds every sample.
pub struct Outputs {
    out: PathBuf,
    csv: CsvWriter<BufWriter<fs::File>>,
    plots: RunPlots,
}

impl Outputs {
    /// Creates `out` and its trace.csv.
    pub fn create(scn: &Scenario, out: &Path) -> Result<Self> {
        fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        let path = out.join("trace.csv");
        let f =
            fs::File::create(&path).with_context(|| format!("cannot create {}", path.display()))?;
        Ok(Self {
            out: out.to_path_buf(),
            csv: CsvWriter::new(BufWriter::with_capacity(1 << 16, f)),
            plots: RunPlots::new(scn),
        })
    }

    /// Closes trace.csv, writes summary.json and the plots (with `split`,
    /// on two threads).
    pub fn finish(self, summary: &Summary, split: bool) -> Result<()> {
        let csv = self.out.join("trace.csv");
        self.csv
            .finish()
            .with_context(|| format!("cannot write {}", csv.display()))?;
        let json = self.out.join("summary.json");
        fs::write(&json, serde_json::to_string_pretty(summary)? + "\n")
            .with_context(|| format!("cannot write {}", json.display()))?;
        // The plots' scenario is the summary's; RunPlots kept the curves.
        self.plots.write(summary, &self.out, split)
    }
}

impl SampleSink for Outputs {
    fn sample(&mut self, s: &wl_sim::Sample) {
        self.csv.write(s);
        self.plots.sample(s);
    }
}

/// Samples handed to the output thread at a time (2.56 s of a 10 ms trace).
const OUTPUT_BATCH: usize = 256;

/// [`Outputs`] on a thread of their own: the run hands its samples over in
/// batches and steps on while the second core formats trace.csv and
/// decimates the plots' curves (a third of the process's instructions).
/// The channel holds a few batches, so memory stays bounded for any
/// length of run; the files are the same bytes as written in line.
pub struct OutputThread {
    batch: Vec<wl_sim::Sample>,
    tx: Option<std::sync::mpsc::SyncSender<Vec<wl_sim::Sample>>>,
    /// Batches the thread has written, emptied, to be filled again: a new
    /// 128 kB batch each time would be a fresh mapping, page faults and
    /// all, from the allocator.
    spent: std::sync::mpsc::Receiver<Vec<wl_sim::Sample>>,
    worker: std::thread::JoinHandle<Outputs>,
}

impl OutputThread {
    /// Starts the thread that writes into `outputs`.
    pub fn start(mut outputs: Outputs) -> Result<Self> {
        // 16 batches (about 2 MB): the writer is the faster of the two, so
        // the run does not wait on it unless the machine takes its core.
        let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<wl_sim::Sample>>(16);
        let (spent_tx, spent) = std::sync::mpsc::channel();
        let worker = std::thread::Builder::new()
            .name("outputs".into())
            .spawn(move || {
                for mut batch in rx {
                    for s in &batch {
                        outputs.sample(s);
                    }
                    batch.clear();
                    // The run may have finished and gone: nothing to return.
                    let _ = spent_tx.send(batch);
                }
                outputs
            })
            .context("cannot start the thread writing trace.csv")?;
        Ok(Self {
            batch: Vec::with_capacity(OUTPUT_BATCH),
            tx: Some(tx),
            spent,
            worker,
        })
    }

    fn send(&mut self) {
        if self.batch.is_empty() {
            return;
        }
        let next = self
            .spent
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(OUTPUT_BATCH));
        let full = std::mem::replace(&mut self.batch, next);
        // A send fails only when the thread has gone (panicked): `finish`
        // reports it, and no later sample is handed over.
        if self.tx.as_ref().is_some_and(|tx| tx.send(full).is_err()) {
            self.tx = None;
        }
    }

    /// Hands over what is left and waits for the thread: the outputs, with
    /// every sample in them.
    pub fn finish(mut self) -> Result<Outputs> {
        self.send();
        drop(self.tx.take());
        self.worker
            .join()
            .map_err(|_| anyhow::anyhow!("the thread writing trace.csv and the plots panicked"))
    }
}

impl SampleSink for OutputThread {
    fn sample(&mut self, s: &wl_sim::Sample) {
        self.batch.push(s.clone());
        if self.batch.len() >= OUTPUT_BATCH {
            self.send();
        }
    }
}

/// Whether a second core is idle now: the kernel's count of runnable
/// threads (`procs_running` in /proc/stat, this one included) is below
/// the CPUs this process may use. On a busy machine a second thread only
/// queues behind other work (measured slower there: docs/measurements.md),
/// so the outputs stay in line.
pub fn spare_core() -> bool {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cpus < 2 {
        return false;
    }
    let running = fs::read_to_string("/proc/stat").ok().and_then(|s| {
        s.lines()
            .find_map(|l| l.strip_prefix("procs_running "))
            .and_then(|v| v.trim().parse::<usize>().ok())
    });
    running.is_none_or(|n| n < cpus)
}

/// The model's name as summaries give it.
pub fn model_name(s: &ScenarioSetup) -> &'static str {
    s.config.plant.plant.model.name()
}

/// Runs `s`, streaming every sample into `sink` and into the summary it
/// returns (unfinished, so callers can also read its grade metrics); no
/// sample is kept.
pub fn execute_into(
    s: &ScenarioSetup,
    sink: &mut dyn SampleSink,
    progress: &mut dyn FnMut(f64),
) -> Result<(SummaryBuilder, RunInfo)> {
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
    let mut summary = SummaryBuilder::new(&s.scenario);
    let info = wl_sim::simulate_into(
        &s.scenario,
        &stack,
        s.mode,
        &mut (&mut summary, sink),
        progress,
    )?;
    Ok((summary, info))
}

/// The summary.json of a run [`execute_into`] made.
pub fn finish_summary(s: &ScenarioSetup, b: &SummaryBuilder, info: &RunInfo) -> Summary {
    b.finish(
        s.mode.name(),
        model_name(s),
        info.step_s,
        info.control_period_s,
    )
}

/// `wheel-loader simulate`.
pub fn run(a: &Args) -> Result<()> {
    let m = &a.machine;
    let mode = a.mode.map(|m| m.0);
    let mut s = setup_with(&a.scenario, &m.params, &m.overlay, m.model(), mode)?;
    if let Some(bag) = &a.cmd_vel_bag {
        if s.replay_cmd_vel(bag, &a.namespace)?.steers() {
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
    let two = a.threads.map_or_else(spare_core, |n| n >= 2);
    let outputs = Outputs::create(&s.scenario, &a.out)?;
    let mut progress = |f: f64| {
        // Only show the bar once a run has taken over a second.
        if started.elapsed().as_secs_f64() > 1.0 {
            bar.set_position((f * 1000.0) as u64);
            bar.set_message(format!("{:.0}/{duration:.0} s", f * duration));
        }
    };
    let (b, info, outputs) = if two {
        let mut thread = OutputThread::start(outputs)?;
        let (b, info) = execute_into(&s, &mut thread, &mut progress)?;
        (b, info, thread.finish()?)
    } else {
        let mut outputs = outputs;
        let (b, info) = execute_into(&s, &mut outputs, &mut progress)?;
        (b, info, outputs)
    };
    bar.finish_and_clear();
    let summary = finish_summary(&s, &b, &info);
    outputs.finish(&summary, two)?;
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
