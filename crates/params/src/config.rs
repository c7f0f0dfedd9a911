//! The whole machine configuration, as the batch simulator and the launcher
//! read it: every node's section, with keys no node reads reported.

use crate::control::{read_cruise, read_optimizer, CruiseConfig, OptimizerConfig};
use crate::error::{ParamError, ParamErrorKind};
use crate::file::{node_matches, ParamFile};
use crate::imu::{read_terrain_pitch, TerrainPitchConfig};
use crate::machine::{read_plant, PlantConfig};
use crate::reader::Reader;
use std::collections::BTreeSet;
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
        let mut used: Vec<(String, BTreeSet<String>)> = Vec::new();
        let plant_map = f.for_node("/plant_sim");
        let rp = Reader::new(&plant_map, &f.path);
        let plant = read_plant(&rp)?;
        used.push(("/plant_sim".into(), rp.used()));
        let opt_map = f.for_node("/power_optimizer");
        let ro = Reader::new(&opt_map, &f.path);
        let optimizer = read_optimizer(&ro, &plant.plant)?;
        used.push(("/power_optimizer".into(), ro.used()));
        let cr_map = f.for_node("/cruise_controller");
        let rc = Reader::new(&cr_map, &f.path);
        let cruise = read_cruise(&rc, &plant.plant)?;
        used.push(("/cruise_controller".into(), rc.used()));
        let tp_map = f.for_node("/terrain_pitch");
        let rt = Reader::new(&tp_map, &f.path);
        let terrain_pitch = read_terrain_pitch(&rt)?;
        used.push(("/terrain_pitch".into(), rt.used()));

        for s in &f.sections {
            let readers: Vec<&BTreeSet<String>> = used
                .iter()
                .filter(|(node, _)| node_matches(&s.pattern, node))
                .map(|(_, u)| u)
                .collect();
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
        Ok(Self {
            plant,
            optimizer,
            cruise,
            terrain_pitch,
        })
    }
}
