//! The sweep's results: one row per run (its axis values, `ok` or the
//! error, its metrics), written as CSV and Arrow IPC, read back from CSV
//! to merge shards, and drawn as metric-against-parameter plots.

use anyhow::{bail, ensure, Context, Result};
use std::path::Path;
use std::sync::Arc;
use wl_analysis::plot::{write_svg, Figure, LineStyle, Panel, Series};
use wl_sim::trace::push_value;
use wl_sim::{Scenario, Summary};

/// Columns before the axes and between axes and metrics.
const RUN: &str = "run";
const STATUS: &str = "status";
const ERROR: &str = "error";

/// How one run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The metrics, in [`Table::metrics`] order (`None`: not defined for
    /// this run, e.g. a segment never reached).
    Ok(Vec<Option<f64>>),
    /// Why the run failed.
    Failed(String),
}

/// One run's row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Index in the sweep (0-based, the spec's run order).
    pub run: u64,
    /// Axis values, in [`Table::axes`] order.
    pub point: Vec<f64>,
    /// Metrics or error.
    pub outcome: Outcome,
}

/// Every run's row.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Swept columns.
    pub axes: Vec<String>,
    /// Metric columns.
    pub metrics: Vec<String>,
    /// Rows in run order.
    pub rows: Vec<Row>,
}

/// The metric columns for runs of `scn`: the summary's scalars, then each
/// terrain segment's, named `<segment>.<metric>`.
pub fn metric_names(scn: &Scenario) -> Vec<String> {
    let mut m: Vec<String> = [
        "recorded_s",
        "distance_m",
        "final_speed_kmh",
        "mean_abs_error_kmh",
        "max_dip_on_grades_kmh",
        "mean_abs_error_on_grades_kmh",
        "max_step_overshoot_percent",
        "max_settling_time_2pct_s",
        "peak_dp_bar",
        "peak_dp_t_s",
        "engine_rpm_min",
        "engine_rpm_max",
        "stroke_saturated_s",
        "relief_open_s",
        "engine_energy_mj",
        "relief_energy_kj",
        "brake_energy_kj",
        "fuel_g",
        "engine_stalled",
    ]
    .map(String::from)
    .to_vec();
    for seg in scn.terrain.segments() {
        for f in [
            "traverse_s",
            "min_speed_kmh",
            "max_abs_error_kmh",
            "max_dp_bar",
            "exit_overshoot_percent",
        ] {
            m.push(format!("{}.{f}", seg.name));
        }
    }
    m
}

/// A run's metrics, in [`metric_names`] order for the scenario the run
/// had (its segments by position: a sweep changes values, not names).
pub fn metrics(
    s: &Summary,
    grades: wl_sim::metrics::GradeMetrics,
    mean_abs_error_kmh: f64,
) -> Vec<Option<f64>> {
    let settle = s.steps.iter().map(|k| k.settling_time_2pct_s);
    let mut m = vec![
        Some(s.recorded_s),
        Some(s.distance_m),
        Some(s.final_speed_kmh),
        Some(mean_abs_error_kmh),
        grades.max_dip_kmh,
        grades.mean_abs_error_kmh,
        s.steps.iter().map(|k| k.overshoot_percent).reduce(f64::max),
        // A step that never settled makes the worst settling undefined.
        if s.steps.is_empty() {
            None
        } else {
            settle
                .collect::<Option<Vec<f64>>>()
                .and_then(|v| v.into_iter().reduce(f64::max))
        },
        Some(s.peak_dp_bar),
        Some(s.peak_dp_t_s),
        Some(s.engine_rpm_min),
        Some(s.engine_rpm_max),
        Some(s.stroke_saturated_s),
        Some(s.relief_open_s),
        Some(s.engine_energy_mj),
        Some(s.relief_energy_kj),
        Some(s.brake_energy_kj),
        Some(s.fuel_g),
        Some(f64::from(u8::from(s.engine_stalled))),
    ];
    for g in &s.segments {
        m.extend([
            g.traverse_s,
            g.min_speed_kmh,
            g.max_abs_error_kmh,
            g.max_dp_bar,
            g.exit_overshoot_percent,
        ]);
    }
    m
}

/// A CSV field: quoted when it holds a comma, quote or line break.
fn quoted(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Splits one CSV line (RFC 4180 quoting, no line breaks inside fields:
/// errors are written on one line).
fn fields(line: &str) -> Result<Vec<String>> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut was_quoted = false;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (false, ',') => {
                out.push(std::mem::take(&mut cur));
                was_quoted = false;
            }
            (false, '"') if cur.is_empty() && !was_quoted => {
                quoted = true;
                was_quoted = true;
            }
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                cur.push('"');
            }
            (true, '"') => quoted = false,
            _ => cur.push(c),
        }
    }
    ensure!(!quoted, "unterminated quote");
    out.push(cur);
    Ok(out)
}

impl Table {
    /// The table as CSV: `run`, the axes, `status` (`ok` | `error`),
    /// `error`, the metrics; values loss-free as in trace.csv, an
    /// undefined metric empty.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let mut head = vec![RUN.to_string()];
        head.extend(self.axes.iter().cloned());
        head.extend([STATUS.to_string(), ERROR.to_string()]);
        head.extend(self.metrics.iter().cloned());
        s.push_str(&head.iter().map(|h| quoted(h)).collect::<Vec<_>>().join(","));
        s.push('\n');
        let mut f = zmij::Buffer::new();
        for r in &self.rows {
            s.push_str(&r.run.to_string());
            for v in &r.point {
                s.push(',');
                push_value(&mut s, *v, &mut f);
            }
            match &r.outcome {
                Outcome::Ok(m) => {
                    s.push_str(",ok,");
                    for v in m {
                        s.push(',');
                        if let Some(v) = v {
                            push_value(&mut s, *v, &mut f);
                        }
                    }
                }
                Outcome::Failed(e) => {
                    s.push_str(",error,");
                    s.push_str(&quoted(&e.replace(['\n', '\r'], " ")));
                    for _ in &self.metrics {
                        s.push(',');
                    }
                }
            }
            s.push('\n');
        }
        s
    }

    /// Reads [`Table::to_csv`]'s text back (a shard's `runs.csv`).
    pub fn from_csv(text: &str, label: &str) -> Result<Self> {
        let mut lines = text.lines();
        let head = fields(lines.next().with_context(|| format!("{label}: empty"))?)?;
        let status_at = head
            .iter()
            .position(|h| h == STATUS)
            .with_context(|| format!("{label}: no `{STATUS}` column"))?;
        ensure!(
            head.first().map(String::as_str) == Some(RUN)
                && head.get(status_at + 1).map(String::as_str) == Some(ERROR),
            "{label}: not a sweep table (columns {RUN}, axes, {STATUS}, {ERROR}, metrics)"
        );
        let axes = head[1..status_at].to_vec();
        let metrics = head[status_at + 2..].to_vec();
        let num = |s: &str, line: usize| -> Result<f64> {
            s.parse::<f64>()
                .with_context(|| format!("{label}:{line}: `{s}` is not a number"))
        };
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            let line = i + 2;
            let f = fields(l).with_context(|| format!("{label}:{line}"))?;
            ensure!(
                f.len() == head.len(),
                "{label}:{line}: {} fields for {} columns",
                f.len(),
                head.len()
            );
            let run = f[0]
                .parse::<u64>()
                .with_context(|| format!("{label}:{line}: run `{}`", f[0]))?;
            let point = f[1..status_at]
                .iter()
                .map(|v| num(v, line))
                .collect::<Result<Vec<_>>>()?;
            let outcome = match f[status_at].as_str() {
                "ok" => Outcome::Ok(
                    f[status_at + 2..]
                        .iter()
                        .map(|v| {
                            if v.is_empty() {
                                Ok(None)
                            } else {
                                num(v, line).map(Some)
                            }
                        })
                        .collect::<Result<Vec<_>>>()?,
                ),
                "error" => Outcome::Failed(f[status_at + 1].clone()),
                other => bail!("{label}:{line}: status `{other}` (ok | error)"),
            };
            rows.push(Row {
                run,
                point,
                outcome,
            });
        }
        Ok(Self {
            axes,
            metrics,
            rows,
        })
    }

    /// The table as an Arrow IPC file (`pandas.read_feather`,
    /// `polars.read_ipc`): `run` UInt64, axes Float64, `status` and
    /// `error` Utf8, metrics Float64 (null where undefined or failed).
    pub fn to_arrow(&self) -> Result<Vec<u8>> {
        use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
        use arrow_schema::{DataType, Field, Schema};
        let mut fields = vec![Field::new(RUN, DataType::UInt64, false)];
        let mut cols: Vec<ArrayRef> = vec![Arc::new(UInt64Array::from_iter_values(
            self.rows.iter().map(|r| r.run),
        ))];
        for (j, a) in self.axes.iter().enumerate() {
            fields.push(Field::new(a, DataType::Float64, false));
            cols.push(Arc::new(Float64Array::from_iter_values(
                self.rows.iter().map(|r| r.point[j]),
            )));
        }
        fields.push(Field::new(STATUS, DataType::Utf8, false));
        cols.push(Arc::new(StringArray::from_iter_values(
            self.rows.iter().map(|r| match r.outcome {
                Outcome::Ok(_) => "ok",
                Outcome::Failed(_) => "error",
            }),
        )));
        fields.push(Field::new(ERROR, DataType::Utf8, true));
        cols.push(Arc::new(StringArray::from_iter(self.rows.iter().map(
            |r| match &r.outcome {
                Outcome::Ok(_) => None,
                Outcome::Failed(e) => Some(e.as_str()),
            },
        ))));
        for (j, m) in self.metrics.iter().enumerate() {
            fields.push(Field::new(m, DataType::Float64, true));
            cols.push(Arc::new(Float64Array::from_iter(self.rows.iter().map(
                |r| match &r.outcome {
                    Outcome::Ok(v) => v.get(j).copied().flatten(),
                    Outcome::Failed(_) => None,
                },
            ))));
        }
        let schema = Arc::new(Schema::new(fields));
        let batch = RecordBatch::try_new(schema.clone(), cols)?;
        let mut buf = Vec::new();
        let mut w = arrow_ipc::writer::FileWriter::try_new(&mut buf, &schema)?;
        w.write(&batch)?;
        w.finish()?;
        drop(w);
        Ok(buf)
    }

    /// Writes `runs.csv`, `runs.arrow` and the plots into `out`.
    pub fn write(&self, plots: &[super::spec::PlotSpec], out: &Path) -> Result<()> {
        std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
        let csv = out.join("runs.csv");
        std::fs::write(&csv, self.to_csv())
            .with_context(|| format!("cannot write {}", csv.display()))?;
        let arrow = out.join("runs.arrow");
        std::fs::write(&arrow, self.to_arrow()?)
            .with_context(|| format!("cannot write {}", arrow.display()))?;
        if plots.is_empty() {
            return Ok(());
        }
        let dir = out.join("plots");
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        for p in plots {
            let Some(xj) = self.axes.iter().position(|a| *a == p.x) else {
                bail!("plot x `{}` is not a swept column", p.x);
            };
            let mut fig = Figure::new(format!("{} runs", self.rows.len()), p.x.clone());
            for y in &p.y {
                let Some(yj) = self.metrics.iter().position(|m| m == y) else {
                    bail!(
                        "plot y `{y}` is not a metric (one of: {})",
                        self.metrics.join(", ")
                    );
                };
                let (xs, ys): (Vec<f64>, Vec<f64>) = self
                    .rows
                    .iter()
                    .filter_map(|r| match &r.outcome {
                        Outcome::Ok(m) => Some((r.point[xj], m[yj]?)),
                        Outcome::Failed(_) => None,
                    })
                    .unzip();
                fig = fig.with_panel(
                    Panel::new(y.clone(), y.clone())
                        .with_series(Series::new(y.clone(), xs, ys).with_style(LineStyle::Points)),
                );
            }
            let name =
                format!("{}_vs_{}.svg", p.y.join("+"), p.x).replace(['/', '\\', ' ', '*'], "_");
            write_svg(&fig, &dir.join(&name))
                .with_context(|| format!("cannot write {}", dir.join(&name).display()))?;
        }
        Ok(())
    }
}
