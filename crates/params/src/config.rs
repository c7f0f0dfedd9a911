//! The whole machine configuration, as the batch simulator and the nodes
//! read it: every node's section, with keys no node reads reported.

use crate::control::{read_cruise, read_optimizer, CruiseConfig, OptimizerConfig};
use crate::error::{ParamError, ParamErrorKind};
use crate::file::{node_matches, Entry, ParamFile};
use crate::imu::{read_terrain_pitch, TerrainPitchConfig};
use crate::machine::{read_plant, PlantConfig};
use crate::reader::{Reader, Spec};
use crate::ros::{read_node_ros, NodeRosConfig};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Node names of the node set, as in the parameter file.
pub const NODE_NAMES: [&str; 4] = [
    "plant_sim",
    "power_optimizer",
    "cruise_controller",
    "terrain_pitch",
];

/// Every node's parameters from one file.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineConfig {
    /// plant_sim.
    pub plant: PlantConfig,
    /// power_optimizer.
    pub optimizer: OptimizerConfig,
    /// cruise_controller.
    pub cruise: CruiseConfig,
    /// terrain_pitch.
    pub terrain_pitch: TerrainPitchConfig,
    /// Each node's ROS-level keys, in [`NODE_NAMES`] order.
    pub ros: [NodeRosConfig; 4],
}

/// One node's parameters as loaded: the flat map it declares and what each
/// key may hold.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeParams {
    /// Fully qualified node name the sections were matched against.
    pub fq_name: String,
    /// Every parameter the node reads, with its value and where it was given.
    pub entries: BTreeMap<String, Entry>,
    /// Type and range of every key the node read.
    pub specs: BTreeMap<String, Spec>,
}

/// A configuration with each node's parameter map.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The typed configuration.
    pub config: MachineConfig,
    /// Each node's map, in [`NODE_NAMES`] order.
    pub nodes: Vec<NodeParams>,
}

/// One node's typed part.
enum Part {
    Plant(Box<PlantConfig>),
    Optimizer(OptimizerConfig),
    Cruise(Box<CruiseConfig>),
    Terrain(TerrainPitchConfig),
}

/// Reads node `i` ([`NODE_NAMES`] order); the controllers need the plant.
fn read_part(i: usize, r: &Reader, plant: Option<&PlantConfig>) -> Result<Part, ParamError> {
    let need_plant =
        || plant.ok_or_else(|| r.error("", ParamErrorKind::Invalid("plant_sim read first".into())));
    Ok(match i {
        0 => Part::Plant(Box::new(read_plant(r)?)),
        1 => Part::Optimizer(read_optimizer(r, &need_plant()?.plant)?),
        2 => Part::Cruise(Box::new(read_cruise(r, &need_plant()?.plant)?)),
        _ => Part::Terrain(read_terrain_pitch(r)?),
    })
}

impl MachineConfig {
    /// Loads `path` for nodes in namespace `/`.
    pub fn load(path: &Path) -> Result<Self, ParamError> {
        Self::from_file(&ParamFile::load(path)?)
    }

    /// Loads `base` with `overlays` on top (later files win, as several
    /// `--params-file` do in rcl).
    pub fn load_with(base: &Path, overlays: &[std::path::PathBuf]) -> Result<Self, ParamError> {
        let mut f = ParamFile::load(base)?;
        for o in overlays {
            f.overlay(ParamFile::load(o)?);
        }
        Self::from_file(&f)
    }

    /// Reads every node from a parsed file; unknown keys and sections that
    /// match no node are errors.
    pub fn from_file(f: &ParamFile) -> Result<Self, ParamError> {
        let names = NODE_NAMES.map(|n| format!("/{n}"));
        let none = BTreeMap::new();
        Ok(Self::from_files(
            std::slice::from_ref(f),
            &names,
            [&none, &none, &none, &none],
        )?
        .config)
    }

    /// Reads every node from `files` (later files override earlier ones, as
    /// repeated `--params-file` do), node `i` of [`NODE_NAMES`] under the
    /// fully qualified name `fq_names[i]`, with `overrides[i]` (`-p`) on top.
    /// Sections that match no node, keys no matching node reads and
    /// overrides of unknown keys are errors.
    pub fn from_files(
        files: &[ParamFile],
        fq_names: &[String; 4],
        overrides: [&BTreeMap<String, Entry>; 4],
    ) -> Result<Loaded, ParamError> {
        let label = files
            .last()
            .map_or("<no file>".to_string(), |f| f.path.clone());
        let mut maps: Vec<BTreeMap<String, Entry>> = Vec::new();
        for (name, over) in fq_names.iter().zip(overrides) {
            let mut m = BTreeMap::new();
            for f in files {
                m.extend(f.for_node(name));
            }
            m.extend(over.iter().map(|(k, v)| (k.clone(), v.clone())));
            maps.push(m);
        }
        let mut parts = Vec::new();
        let mut ros = Vec::new();
        let mut used: Vec<BTreeSet<String>> = Vec::new();
        let mut nodes = Vec::new();
        let mut plant: Option<PlantConfig> = None;
        for (i, map) in maps.iter().enumerate() {
            let r = Reader::new(map, &label);
            let part = read_part(i, &r, plant.as_ref())?;
            if let Part::Plant(p) = &part {
                plant = Some((**p).clone());
            }
            parts.push(part);
            ros.push(read_node_ros(&r)?);
            for k in overrides[i].keys() {
                if !r.used().contains(k) {
                    return Err(r.error(k, ParamErrorKind::Unknown));
                }
            }
            let u = r.used();
            nodes.push(NodeParams {
                fq_name: fq_names[i].clone(),
                entries: map
                    .iter()
                    .filter(|(k, _)| u.contains(*k))
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect(),
                specs: r.specs(),
            });
            used.push(u);
        }
        for f in files {
            for s in &f.sections {
                let readers: Vec<&BTreeSet<String>> = fq_names
                    .iter()
                    .zip(&used)
                    .filter(|(node, _)| node_matches(&s.pattern, node))
                    .map(|(_, u)| u)
                    .collect();
                // A renamed node's default section may stay in a shared file.
                let default_node = || {
                    NODE_NAMES
                        .iter()
                        .any(|n| node_matches(&s.pattern, &format!("/{n}")))
                };
                if readers.is_empty() && default_node() {
                    continue;
                }
                if readers.is_empty() {
                    return Err(ParamError {
                        file: f.path.clone(),
                        line: Some(s.line),
                        key: s.pattern.clone(),
                        kind: ParamErrorKind::Syntax(format!(
                            "no node of the set is called `{}`",
                            s.pattern
                        )),
                    });
                }
                for (key, e) in &s.entries {
                    if !readers.iter().any(|u| u.contains(key)) {
                        return Err(ParamError {
                            file: e.origin.file.clone(),
                            line: e.origin.line,
                            key: key.clone(),
                            kind: ParamErrorKind::Unknown,
                        });
                    }
                }
            }
        }
        let (mut optimizer, mut cruise, mut terrain_pitch) = (None, None, None);
        for p in parts {
            match p {
                Part::Plant(_) => {}
                Part::Optimizer(c) => optimizer = Some(c),
                Part::Cruise(c) => cruise = Some(*c),
                Part::Terrain(c) => terrain_pitch = Some(c),
            }
        }
        let (Some(plant), Some(optimizer), Some(cruise), Some(terrain_pitch)) =
            (plant, optimizer, cruise, terrain_pitch)
        else {
            unreachable!("read_part gives one part per node")
        };
        let config = Self {
            plant,
            optimizer,
            cruise,
            terrain_pitch,
            ros: [ros[0], ros[1], ros[2], ros[3]],
        };
        Ok(Loaded { config, nodes })
    }

    fn put(&mut self, p: Part) {
        match p {
            Part::Plant(c) => self.plant = *c,
            Part::Optimizer(c) => self.optimizer = c,
            Part::Cruise(c) => self.cruise = *c,
            Part::Terrain(c) => self.terrain_pitch = c,
        }
    }

    /// This configuration with node `i`'s ([`NODE_NAMES`] order) part read
    /// again from `entries`, checked exactly as at start-up (types, ranges,
    /// rules across keys such as contiguous gain bands); the controllers
    /// keep the current plant. The run-time parameter set of a node.
    pub fn with_node(
        &self,
        i: usize,
        entries: &BTreeMap<String, Entry>,
        label: &str,
    ) -> Result<Self, ParamError> {
        let r = Reader::new(entries, label);
        let part = read_part(i, &r, Some(&self.plant))?;
        let ros = read_node_ros(&r)?;
        if let Some(k) = entries.keys().find(|k| !r.used().contains(*k)) {
            return Err(r.error(k, ParamErrorKind::Unknown));
        }
        let mut c = self.clone();
        c.put(part);
        if let Some(slot) = c.ros.get_mut(i) {
            *slot = ros;
        }
        Ok(c)
    }
}
