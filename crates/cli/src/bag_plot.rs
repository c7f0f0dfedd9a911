//! `wheel-loader bag-plot`: `simulate`'s plots (and trace.csv, summary.json)
//! from a rosbag2 bag of the node set, in MCAP or sqlite3 storage, written
//! by `ros2 bag record` or `wheel-loader record`. The run is rebuilt from
//! `/plant_sim/sample` (every value of a trace row) joined with
//! `/cruise_controller/terms`, exactly as `launch --scenario` rebuilds it.

use crate::bag;
use anyhow::{bail, Context as _, Result};
use std::path::PathBuf;
use wl_msgs::std_msgs::Float64MultiArray;
use wl_msgs::topics;
use wl_sim::sample_codec::{decode_sample, decode_terms, TraceJoiner};
use wl_sim::{Mode, Scenario};

/// Arguments of `bag-plot`.
#[derive(clap::Args)]
pub struct Args {
    /// The bag: a rosbag2 directory (metadata.yaml and .mcap or .db3 files) or one such file.
    pub bag: PathBuf,
    /// Output directory for trace.csv, summary.json and plots/.
    #[arg(long)]
    pub out: PathBuf,
    /// The scenario that was run, for its terrain segments (shading, per-segment
    /// summary); without it the run is summarised as level ground.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Parameter file (model name, plant step and control period).
    #[arg(long, default_value = "config/iha_machine.yaml")]
    pub params: PathBuf,
    /// The machine's namespace in the bag (`/loader1`: its samples are on
    /// `/loader1/plant_sim/sample`), as `launch --namespace` ran it.
    #[arg(long, value_name = "NS", default_value = "/", value_parser = crate::launch::parse_namespace)]
    pub namespace: String,
}

/// `wheel-loader bag-plot`.
pub fn run(a: &Args) -> Result<()> {
    let sample_topic = topics::PLANT_SAMPLE.in_namespace(&a.namespace);
    let terms_topic = topics::CRUISE_TERMS.in_namespace(&a.namespace);
    let contents = bag::read(&a.bag, &[&sample_topic, &terms_topic])?;
    if let Some(why) = &contents.truncated {
        eprintln!("bag-plot: the bag ends early ({why}); using the messages before that");
    }
    let mut rec = TraceJoiner::new();
    let mut bad = 0usize;
    for m in &contents.messages {
        let Ok(v) = bag::decode::<Float64MultiArray>(&m.data) else {
            bad += 1;
            continue;
        };
        if m.topic == sample_topic {
            match decode_sample(&v.data) {
                Some((s, stamp)) => rec.add_sample(s, stamp),
                None => bad += 1,
            }
        } else if let Some((stamp, t)) = decode_terms(&v.data) {
            rec.add_terms(stamp, t);
        } else {
            bad += 1;
        }
    }
    if rec.is_empty() {
        bail!(
            "{}: no {} messages (record it, e.g. `wheel-loader record` or `ros2 bag record -a`)",
            a.bag.display(),
            sample_topic
        );
    }
    let end_s = rec.last_time_s().unwrap_or(0.0);
    let setup = match &a.scenario {
        Some(s) => crate::simulate::setup(s, &a.params, None, None)?,
        None => {
            let name = a
                .bag
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("bag")
                .to_string();
            let mut scenario = Scenario::flat(&name, end_s);
            scenario.description = format!("recorded in {}", a.bag.display());
            crate::simulate::ScenarioSetup {
                scenario,
                config: wl_params::MachineConfig::load(&a.params)?,
                mode: Mode::FeedbackFf,
            }
        }
    };
    let n = rec.len();
    let wall_s = match (contents.messages.first(), contents.messages.last()) {
        (Some(a), Some(b)) => b.time_ns.saturating_sub(a.time_ns) as f64 * 1e-9,
        _ => 0.0,
    };
    let (trace, missing) = rec.into_trace(setup.config.plant.step_s, setup.config.cruise.period_s);
    let summary = crate::simulate::summary(&setup, &trace);
    crate::simulate::write_outputs(&setup, &trace, &summary, &a.out)
        .with_context(|| format!("cannot write the plots of {}", a.bag.display()))?;
    eprintln!(
        "bag-plot: {n} samples ({:.2} s to {end_s:.2} s of plant time, recorded over {wall_s:.1} s; {missing} without controller terms, {bad} undecodable) -> {} (trace.csv, summary.json, plots/*.svg)",
        trace.samples.first().map_or(0.0, |s| s.state.t_s),
        a.out.display()
    );
    Ok(())
}
