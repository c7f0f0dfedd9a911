//! The sweep spec (docs/sweep.md): a base run, the swept parameters and
//! scenario fields, how they are sampled, and the plots to draw.
//!
//! Every point of the sample is fixed by the spec alone (a grid's order, a
//! seeded generator drawn in run order), so any shard of the sweep, on any
//! machine, computes the same runs as the whole sweep does.

use anyhow::{bail, ensure, Context, Result};
use saphyr::{LoadableYamlNode, Scalar, Yaml};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use wl_params::{Entry, Origin, ParamFile, ParamValue, Section};
use wl_sim::rng::SplitMix64;

/// The most runs one sweep may hold (a grid multiplies quickly).
pub const MAX_RUNS: usize = 1_000_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    scenario: PathBuf,
    #[serde(default)]
    params: Option<PathBuf>,
    #[serde(default)]
    overlays: Vec<PathBuf>,
    #[serde(default)]
    model: Option<String>,
    #[serde(default)]
    mode: Option<String>,
    sample: RawSample,
    #[serde(default)]
    parameters: Vec<RawAxis>,
    #[serde(default)]
    fields: Vec<RawAxis>,
    #[serde(default)]
    plots: Vec<PlotSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
enum RawSample {
    Grid,
    Random { runs: usize, seed: u64 },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    /// Parameter key (`parameters`) or scenario field path (`fields`).
    name: String,
    /// Node whose parameter it is (`parameters` only; `/**`, the machine
    /// shared by every node, by default).
    #[serde(default)]
    node: Option<String>,
    #[serde(default)]
    values: Option<Vec<f64>>,
    #[serde(default)]
    range: Option<[f64; 2]>,
    #[serde(default)]
    steps: Option<usize>,
}

/// One plot: metrics (y, one panel each) against a swept axis (x).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// Column of the swept axis.
    pub x: String,
    /// Metric columns.
    pub y: Vec<String>,
}

/// What an axis varies.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A ROS parameter of `node` (pattern as in a parameter file).
    Param {
        /// Node pattern (`/**`, `cruise_controller`).
        node: String,
        /// Dotted key.
        key: String,
    },
    /// A field of the scenario file, by path (`terrain.segments.ramp.slope_deg`).
    Field(Vec<String>),
}

/// How an axis is sampled.
#[derive(Debug, Clone, PartialEq)]
pub enum Domain {
    /// These values (grid: each; random: one of them, uniformly).
    Values(Vec<f64>),
    /// Uniform over `[lo, hi]` (random sample only).
    Range(f64, f64),
}

/// One swept dimension.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Column name in the results (`cruise_controller/regions.low.kp_per_mps`,
    /// `machine.vehicle.mass_kg`, `scenario/terrain.segments.ramp.slope_deg`).
    pub column: String,
    /// What it varies.
    pub target: Target,
    /// Its values.
    pub domain: Domain,
}

/// How the runs are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sampling {
    /// Every combination, the last axis varying fastest.
    Grid,
    /// `runs` points drawn from a generator seeded with `seed`.
    Random {
        /// Number of runs.
        runs: usize,
        /// Seed.
        seed: u64,
    },
}

/// A parsed, checked spec.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The spec's text (kept with the results, so a merge can check its shards).
    pub text: String,
    /// Scenario file (resolved against the spec's directory).
    pub scenario: PathBuf,
    /// The scenario file's text.
    pub scenario_text: String,
    /// Base parameter file.
    pub params: PathBuf,
    /// Overlays on it.
    pub overlays: Vec<PathBuf>,
    /// Model override.
    pub model: Option<wl_model::VehicleModel>,
    /// Mode override.
    pub mode: Option<wl_sim::Mode>,
    /// How the runs are drawn.
    pub sampling: Sampling,
    /// Swept axes, parameters first.
    pub axes: Vec<Axis>,
    /// Plots to draw.
    pub plots: Vec<PlotSpec>,
}

fn resolve(dir: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        dir.join(p)
    }
}

fn domain(a: &RawAxis) -> Result<Domain> {
    let d = match (&a.values, a.range, a.steps) {
        (Some(v), None, None) => {
            ensure!(!v.is_empty(), "`{}`: `values` is empty", a.name);
            Domain::Values(v.clone())
        }
        (None, Some([lo, hi]), None) => Domain::Range(lo, hi),
        (None, Some([lo, hi]), Some(n)) => {
            ensure!(n >= 2, "`{}`: `steps` must be at least 2", a.name);
            Domain::Values(
                (0..n)
                    .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
                    .collect(),
            )
        }
        _ => bail!(
            "`{}`: give `values: [..]`, or `range: [lo, hi]` (random sample) with `steps: N` for a grid",
            a.name
        ),
    };
    let finite = match &d {
        Domain::Values(v) => v.iter().all(|x| x.is_finite()),
        Domain::Range(lo, hi) => lo.is_finite() && hi.is_finite() && lo <= hi,
    };
    ensure!(
        finite,
        "`{}`: values must be finite (and a range lo <= hi)",
        a.name
    );
    Ok(d)
}

impl Spec {
    /// Reads and checks `path`: the files it names exist and parse, every
    /// parameter is one the base file sets for its node (a typo is an error
    /// here, not a thousand failed runs), every field path is in the
    /// scenario file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read sweep spec {}", path.display()))?;
        Self::parse(&text, path)
    }

    /// [`Spec::load`] of `text`, as if read from `path`.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let raw: RawSpec = serde_saphyr::from_str(text).map_err(|e| {
            anyhow::anyhow!("{}: {}", path.display(), e.to_string().replace('\n', " "))
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let scenario = resolve(dir, &raw.scenario);
        let scenario_text = std::fs::read_to_string(&scenario)
            .with_context(|| format!("cannot read scenario {}", scenario.display()))?;
        let params = raw.params.as_deref().map_or_else(
            || PathBuf::from("config/iha_machine.yaml"),
            |p| resolve(dir, p),
        );
        let overlays: Vec<PathBuf> = raw.overlays.iter().map(|p| resolve(dir, p)).collect();
        let model = match &raw.model {
            Some(m) => Some(wl_model::VehicleModel::from_name(m).with_context(|| {
                let names = wl_model::VehicleModel::ALL.map(|v| v.name());
                format!("model `{m}`: {}", names.join(" | "))
            })?),
            None => None,
        };
        let mode = match &raw.mode {
            Some(m) => Some(wl_sim::Mode::from_name(m).with_context(|| {
                let names = wl_sim::Mode::ALL.map(|v| v.name());
                format!("mode `{m}`: {}", names.join(" | "))
            })?),
            None => None,
        };
        let base = base_file(&params, &overlays)?;
        let doc = load_yaml(&scenario_text, &scenario)?;
        let mut axes = Vec::new();
        for a in &raw.parameters {
            let node = a.node.clone().unwrap_or_else(|| "/**".into());
            ensure!(
                base.sections
                    .iter()
                    .any(|s| sets_for(&s.pattern, &node) && s.entries.contains_key(&a.name)),
                "parameter `{}` of node `{node}` is not set in {} (a sweep varies values the file sets; see `wheel-loader simulate --params`)",
                a.name,
                params.display()
            );
            let column = if node == "/**" {
                a.name.clone()
            } else {
                format!("{}/{}", node.trim_start_matches('/'), a.name)
            };
            axes.push(Axis {
                column,
                target: Target::Param {
                    node,
                    key: a.name.clone(),
                },
                domain: domain(a)?,
            });
        }
        for a in &raw.fields {
            ensure!(
                a.node.is_none(),
                "field `{}`: `node` is for parameters",
                a.name
            );
            let path: Vec<String> = a.name.split('.').map(String::from).collect();
            let mut probe = doc.clone();
            set_field(&mut probe, &path, 0.0)
                .with_context(|| format!("field `{}` of {}", a.name, scenario.display()))?;
            axes.push(Axis {
                column: format!("scenario/{}", a.name),
                target: Target::Field(path),
                domain: domain(a)?,
            });
        }
        ensure!(
            !axes.is_empty(),
            "{}: nothing to sweep (give `parameters` or `fields`)",
            path.display()
        );
        let mut seen = std::collections::BTreeSet::new();
        for a in &axes {
            ensure!(seen.insert(&a.column), "`{}` is swept twice", a.column);
        }
        let sampling = match raw.sample {
            RawSample::Grid => {
                let mut n: usize = 1;
                for a in &axes {
                    let Domain::Values(v) = &a.domain else {
                        bail!(
                            "`{}`: a grid needs `values` or `range` with `steps`",
                            a.column
                        );
                    };
                    n = n.saturating_mul(v.len());
                }
                ensure!(n <= MAX_RUNS, "the grid has {n} runs (at most {MAX_RUNS})");
                Sampling::Grid
            }
            RawSample::Random { runs, seed } => {
                ensure!(
                    (1..=MAX_RUNS).contains(&runs),
                    "`sample.random.runs` must be 1..={MAX_RUNS}"
                );
                Sampling::Random { runs, seed }
            }
        };
        for p in &raw.plots {
            ensure!(
                axes.iter().any(|a| a.column == p.x),
                "plot x `{}` is not a swept column ({})",
                p.x,
                axes.iter()
                    .map(|a| a.column.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            ensure!(!p.y.is_empty(), "plot of `{}` has no `y` metrics", p.x);
        }
        Ok(Self {
            text: text.to_string(),
            scenario,
            scenario_text,
            params,
            overlays,
            model,
            mode,
            sampling,
            axes,
            plots: raw.plots,
        })
    }

    /// The axis values of every run, in run order.
    pub fn points(&self) -> Vec<Vec<f64>> {
        match self.sampling {
            Sampling::Grid => {
                let mut out = vec![Vec::new()];
                for a in &self.axes {
                    let Domain::Values(v) = &a.domain else {
                        unreachable!("checked in parse")
                    };
                    out = out
                        .into_iter()
                        .flat_map(|p| {
                            v.iter().map(move |x| {
                                let mut q = p.clone();
                                q.push(*x);
                                q
                            })
                        })
                        .collect();
                }
                out
            }
            Sampling::Random { runs, seed } => {
                let mut g = SplitMix64::new(seed);
                (0..runs)
                    .map(|_| {
                        self.axes
                            .iter()
                            .map(|a| {
                                let u = g.unit();
                                match &a.domain {
                                    Domain::Range(lo, hi) => lo + (hi - lo) * u,
                                    Domain::Values(v) => {
                                        v[((u * v.len() as f64) as usize).min(v.len() - 1)]
                                    }
                                }
                            })
                            .collect()
                    })
                    .collect()
            }
        }
    }

    /// The scenario text and the parameter overlay of one point.
    pub fn apply(&self, point: &[f64]) -> Result<(String, ParamFile)> {
        let mut doc = load_yaml(&self.scenario_text, &self.scenario)?;
        let mut sections: BTreeMap<String, BTreeMap<String, Entry>> = BTreeMap::new();
        for (a, &v) in self.axes.iter().zip(point) {
            match &a.target {
                Target::Field(path) => set_field(&mut doc, path, v)?,
                Target::Param { node, key } => {
                    sections.entry(node.clone()).or_default().insert(
                        key.clone(),
                        Entry {
                            value: ParamValue::Double(v),
                            origin: Origin {
                                file: "<sweep>".into(),
                                line: None,
                            },
                        },
                    );
                }
            }
        }
        let mut text = String::new();
        saphyr::YamlEmitter::new(&mut text)
            .dump(&doc)
            .map_err(|e| anyhow::anyhow!("cannot write the swept scenario: {e}"))?;
        let overlay = ParamFile {
            path: "<sweep>".into(),
            sections: sections
                .into_iter()
                .map(|(pattern, entries)| Section {
                    pattern,
                    line: 0,
                    entries,
                })
                .collect(),
            lines: Vec::new(),
        };
        Ok((text, overlay))
    }
}

/// `cruise_controller` and `/cruise_controller` name the same section.
fn same_node(a: &str, b: &str) -> bool {
    a.trim_start_matches('/') == b.trim_start_matches('/')
}

/// Does a section of `pattern` set parameters of `node`: the same pattern
/// (`/**` for every node), or one that matches the node's name as the
/// nodes read the file (the shipped files say `/**/cruise_controller`, so
/// namespaced machines find their sections).
fn sets_for(pattern: &str, node: &str) -> bool {
    same_node(pattern, node)
        || (!node.contains('*')
            && wl_params::node_matches(pattern, &format!("/{}", node.trim_start_matches('/'))))
}

/// The base parameter file with its overlays.
pub fn base_file(params: &Path, overlays: &[PathBuf]) -> Result<ParamFile> {
    let mut f = ParamFile::load(params)?;
    for o in overlays {
        f.overlay(ParamFile::load(o)?);
    }
    Ok(f)
}

fn load_yaml(text: &str, path: &Path) -> Result<Yaml<'static>> {
    let mut docs =
        Yaml::load_from_str(text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    ensure!(docs.len() == 1, "{}: one YAML document", path.display());
    Ok(into_owned(docs.remove(0)))
}

/// The document with every borrowed string copied (it outlives the text).
fn into_owned(y: Yaml<'_>) -> Yaml<'static> {
    let own = |c: Cow<'_, str>| Cow::Owned(c.into_owned());
    match y {
        Yaml::Value(Scalar::String(s)) => Yaml::Value(Scalar::String(own(s))),
        Yaml::Value(Scalar::Null) => Yaml::Value(Scalar::Null),
        Yaml::Value(Scalar::Boolean(b)) => Yaml::Value(Scalar::Boolean(b)),
        Yaml::Value(Scalar::Integer(i)) => Yaml::Value(Scalar::Integer(i)),
        Yaml::Value(Scalar::FloatingPoint(f)) => Yaml::Value(Scalar::FloatingPoint(f)),
        Yaml::Representation(s, style, tag) => {
            Yaml::Representation(own(s), style, tag.map(|t| Cow::Owned(t.into_owned())))
        }
        Yaml::Sequence(v) => Yaml::Sequence(v.into_iter().map(into_owned).collect()),
        Yaml::Mapping(m) => Yaml::Mapping(
            m.into_iter()
                .map(|(k, v)| (into_owned(k), into_owned(v)))
                .collect(),
        ),
        Yaml::Tagged(t, v) => Yaml::Tagged(Cow::Owned(t.into_owned()), Box::new(into_owned(*v))),
        Yaml::Alias(a) => Yaml::Alias(a),
        Yaml::BadValue => Yaml::BadValue,
    }
}

/// Sets the number at `path` (mapping keys; list items by index or by
/// their `name`) to `v`; the path must lead to an existing number.
fn set_field(doc: &mut Yaml<'static>, path: &[String], v: f64) -> Result<()> {
    let Some((head, rest)) = path.split_first() else {
        return match doc {
            Yaml::Value(Scalar::Integer(_) | Scalar::FloatingPoint(_)) => {
                *doc = Yaml::Value(Scalar::FloatingPoint(v.into()));
                Ok(())
            }
            _ => bail!("is not a number"),
        };
    };
    let next = match doc {
        Yaml::Mapping(m) => m
            .iter_mut()
            .find(|(k, _)| k.as_str() == Some(head.as_str()))
            .map(|(_, v)| v),
        Yaml::Sequence(items) => match head.parse::<usize>() {
            Ok(i) => items.get_mut(i),
            Err(_) => items.iter_mut().find(|item| match item {
                Yaml::Mapping(m) => m
                    .iter()
                    .any(|(k, v)| k.as_str() == Some("name") && v.as_str() == Some(head.as_str())),
                _ => false,
            }),
        },
        _ => None,
    };
    match next {
        Some(n) => set_field(n, rest, v),
        None => bail!("has no key or list item `{head}`"),
    }
}
