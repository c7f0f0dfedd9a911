//! `wheel-loader sweep SPEC.yaml --out DIR`: many batch runs of one
//! scenario over a grid or a seeded random sample of parameters and
//! scenario fields, in parallel on every core, one summary row per run
//! (docs/sweep.md). `--shard K/N` runs every N-th run from the K-th, as a
//! batch scheduler's array job would; `sweep merge` joins the shards into
//! what the whole sweep writes.

mod spec;
mod table;

use anyhow::{bail, ensure, Context, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use spec::{PlotSpec, Spec};
use std::path::{Path, PathBuf};
use std::time::Instant;
use table::{Outcome, Row, Table};
use wl_params::{MachineConfig, ParamFile};
use wl_sim::Scenario;

/// Arguments of `sweep`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Args {
    #[command(subcommand)]
    cmd: Option<Cmd>,
    /// Sweep spec (see config/sweeps/ and docs/sweep.md).
    spec: Option<PathBuf>,
    /// Output directory: runs.csv, runs.arrow, sweep.json, plots/.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only shard K of N (1 <= K <= N): runs K-1, K-1+N, K-1+2N, …
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    shard: Option<(usize, usize)>,
    /// Parallel runs (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Subcommand)]
enum Cmd {
    /// Join the output directories of all N shards of one sweep into the
    /// results the unsharded sweep writes.
    Merge {
        /// The shards' output directories.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("`{s}`: write K/N, e.g. 2/8"))?;
    let k: usize = k
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: K is not a number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("`{s}`: N is not a number"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("`{s}`: need 1 <= K <= N"));
    }
    Ok((k, n))
}

/// What `sweep.json` records beside the table: enough for `merge` to
/// check its shards and draw the plots, and the run's timing.
#[derive(Debug, Serialize, Deserialize)]
struct Meta {
    /// The spec's text, as read.
    spec: String,
    /// The spec's file.
    spec_file: String,
    /// Runs of the whole sweep.
    runs_total: usize,
    /// `[K, N]`; absent for the whole sweep.
    shard: Option<(usize, usize)>,
    /// Runs in this table.
    runs: usize,
    /// Runs that failed.
    failed: usize,
    /// Plots to draw.
    plots: Vec<PlotSpec>,
    /// Wall time of the runs, seconds (not set by merge).
    wall_s: Option<f64>,
    /// Parallel runs used.
    jobs: Option<usize>,
}

/// `wheel-loader sweep`.
pub fn run(a: &Args) -> Result<()> {
    if let Some(Cmd::Merge { shards, out }) = &a.cmd {
        return merge(shards, out);
    }
    let (Some(spec_path), Some(out)) = (&a.spec, &a.out) else {
        bail!("usage: wheel-loader sweep SPEC.yaml --out DIR [--shard K/N] | wheel-loader sweep merge SHARD_DIR... --out DIR");
    };
    let spec = Spec::load(spec_path)?;
    let points = spec.points();
    let total = points.len();
    let (k, n) = a.shard.unwrap_or((1, 1));
    let mine: Vec<(usize, Vec<f64>)> = points
        .into_iter()
        .enumerate()
        .filter(|(i, _)| i % n == k - 1)
        .collect();
    let jobs = a.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .context("cannot start the worker threads")?;
    let base = spec::base_file(&spec.params, &spec.overlays)?;
    let base_scn = Scenario::parse(&spec.scenario_text, &spec.scenario.display().to_string())?;
    let metrics = table::metric_names(&base_scn);
    let bar = indicatif::ProgressBar::new(mine.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "sweep [{bar:40}] {pos}/{len} runs, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    if a.quiet {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let started = Instant::now();
    let rows: Vec<Row> = pool.install(|| {
        mine.par_iter()
            .map(|(i, p)| {
                let outcome = one_run(&spec, &base, p, metrics.len());
                bar.inc(1);
                Row {
                    run: *i as u64,
                    point: p.clone(),
                    outcome,
                }
            })
            .collect()
    });
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    let t = Table {
        axes: spec.axes.iter().map(|x| x.column.clone()).collect(),
        metrics,
        rows,
    };
    let failed = t
        .rows
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Failed(_)))
        .count();
    t.write(&spec.plots, out)?;
    let meta = Meta {
        spec: spec.text.clone(),
        spec_file: spec_path.display().to_string(),
        runs_total: total,
        shard: a.shard,
        runs: t.rows.len(),
        failed,
        plots: spec.plots.clone(),
        wall_s: Some(wall_s),
        jobs: Some(jobs),
    };
    write_meta(&meta, out)?;
    eprintln!(
        "sweep: {} runs{} in {wall_s:.2} s ({:.1} runs/s on {jobs} threads), {failed} failed; results in {} (runs.csv, runs.arrow, sweep.json{})",
        t.rows.len(),
        a.shard.map_or(String::new(), |(k, n)| format!(" (shard {k}/{n} of {total})")),
        t.rows.len() as f64 / wall_s.max(1e-9),
        out.display(),
        if spec.plots.is_empty() { "" } else { ", plots/" }
    );
    Ok(())
}

/// One run's metrics, or why it failed: a bad value, a model that refuses
/// its parameters, even a panic is a row, never a lost sweep.
fn one_run(spec: &Spec, base: &ParamFile, point: &[f64], n_metrics: usize) -> Outcome {
    let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<_> {
        let (text, overlay) = spec.apply(point)?;
        let label = spec.scenario.display().to_string();
        let scn = Scenario::parse(&text, &label)?;
        let mut f = base.clone();
        f.overlay(overlay);
        let config = MachineConfig::from_file(&f)?;
        let s = crate::simulate::setup_from(scn, config, spec.model, spec.mode, &spec.params)?;
        let (b, info) = crate::simulate::execute_into(&s, &mut NoSink, &mut |_| {})?;
        let summary = crate::simulate::finish_summary(&s, &b, &info);
        Ok(table::metrics(
            &summary,
            b.grade_metrics(),
            b.mean_abs_error_kmh(),
        ))
    }));
    match attempt {
        Ok(Ok(m)) if m.len() == n_metrics => Outcome::Ok(m),
        Ok(Ok(m)) => Outcome::Failed(format!(
            "{} metrics for {n_metrics} columns (the run's terrain has other segments)",
            m.len()
        )),
        Ok(Err(e)) => Outcome::Failed(format!("{e:#}")),
        Err(p) => Outcome::Failed(format!(
            "panicked: {}",
            p.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default()
        )),
    }
}

/// A sweep keeps only the summary.
struct NoSink;

impl wl_sim::SampleSink for NoSink {
    fn sample(&mut self, _: &wl_sim::Sample) {}
}

fn write_meta(m: &Meta, out: &Path) -> Result<()> {
    let p = out.join("sweep.json");
    std::fs::write(&p, serde_json::to_string_pretty(m)? + "\n")
        .with_context(|| format!("cannot write {}", p.display()))
}

/// `sweep merge`: every shard of one sweep, each once, into one table.
fn merge(shards: &[PathBuf], out: &Path) -> Result<()> {
    let mut metas = Vec::new();
    let mut rows = Vec::new();
    let mut layout: Option<(Vec<String>, Vec<String>)> = None;
    for d in shards {
        let mp = d.join("sweep.json");
        let meta: Meta = serde_json::from_str(
            &std::fs::read_to_string(&mp)
                .with_context(|| format!("cannot read {}", mp.display()))?,
        )
        .with_context(|| format!("{} is not a sweep's sweep.json", mp.display()))?;
        let cp = d.join("runs.csv");
        let text = std::fs::read_to_string(&cp)
            .with_context(|| format!("cannot read {}", cp.display()))?;
        let t = Table::from_csv(&text, &cp.display().to_string())?;
        ensure!(
            t.rows.len() == meta.runs,
            "{}: {} rows, sweep.json says {}",
            cp.display(),
            t.rows.len(),
            meta.runs
        );
        match &layout {
            None => layout = Some((t.axes.clone(), t.metrics.clone())),
            Some(l) => ensure!(
                *l == (t.axes.clone(), t.metrics.clone()),
                "{}: other columns than {}",
                cp.display(),
                shards[0].display()
            ),
        }
        rows.extend(t.rows);
        metas.push((d, meta));
    }
    let (first_dir, first) = &metas[0];
    let n = first.shard.map_or(1, |s| s.1);
    let mut seen = vec![false; n];
    for (d, m) in &metas {
        ensure!(
            m.spec == first.spec && m.runs_total == first.runs_total,
            "{} is a shard of another sweep than {} (its spec or run count differs)",
            d.display(),
            first_dir.display()
        );
        let (k, mn) = m.shard.unwrap_or((1, 1));
        ensure!(
            mn == n,
            "{} is shard {k}/{mn}, {} is of {n}",
            d.display(),
            first_dir.display()
        );
        ensure!(!seen[k - 1], "shard {k}/{n} is given twice");
        seen[k - 1] = true;
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !seen[k - 1])
        .map(|k| format!("{k}/{n}"))
        .collect();
    ensure!(missing.is_empty(), "shards missing: {}", missing.join(", "));
    rows.sort_by_key(|r| r.run);
    let complete =
        rows.len() == first.runs_total && rows.iter().enumerate().all(|(i, r)| r.run == i as u64);
    ensure!(
        complete,
        "the shards hold {} rows, not runs 0..{} once each",
        rows.len(),
        first.runs_total
    );
    let (axes, metrics) = layout.unwrap_or_default();
    let t = Table {
        axes,
        metrics,
        rows,
    };
    t.write(&first.plots, out)?;
    let failed = t
        .rows
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Failed(_)))
        .count();
    write_meta(
        &Meta {
            spec: first.spec.clone(),
            spec_file: first.spec_file.clone(),
            runs_total: first.runs_total,
            shard: None,
            runs: t.rows.len(),
            failed,
            plots: first.plots.clone(),
            wall_s: None,
            jobs: None,
        },
        out,
    )?;
    eprintln!(
        "sweep merge: {n} shards, {} runs ({failed} failed) -> {}",
        t.rows.len(),
        out.display()
    );
    Ok(())
}
