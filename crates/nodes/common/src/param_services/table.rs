//! docs/reference/parameters.md, generated from the parameter files.

use super::store::ParamStore;
use super::value::type_label;
use anyhow::Result;
use std::collections::BTreeMap;
use wl_params::{MachineConfig, ParamFile};

/// The table of every node's parameters (docs/reference/parameters.md) (from the parameter
/// files and the loader's checks, the one source): type, range or choices,
/// whether it can be set while running, and the file's comment. The
/// machine's keys (`machine.*`, plant_sim only) are one row.
pub fn markdown_table(files: &[ParamFile]) -> Result<String> {
    let names = wl_params::NODE_NAMES.map(|n| format!("/{n}"));
    let none = BTreeMap::new();
    let l = MachineConfig::from_files(files, &names, [&none, &none, &none, &none])?;
    let mut s = String::from(
        "| node | parameter | type | allowed | set at run time | description |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    for (i, node) in wl_params::NODE_NAMES.iter().enumerate() {
        let store = ParamStore::new(i, &l.nodes[i], &l.config, files);
        let mut machine = 0;
        for d in store.descriptors.values() {
            if d.name.starts_with("machine.") {
                machine += 1;
                continue;
            }
            let allowed: Vec<&str> = d
                .additional_constraints
                .split("; ")
                .filter(|c| !c.starts_with("read-only"))
                .collect();
            s.push_str(&format!(
                "| {node} | `{}` | {} | {} | {} | {} |\n",
                d.name,
                type_label(d.type_),
                allowed.join("; ").replace('|', "\\|"),
                if d.read_only { "no" } else { "yes" },
                d.description.replace('|', "\\|")
            ));
        }
        if machine > 0 {
            s.push_str(&format!(
                "| {node} | `machine.*` ({machine} keys) | | as in the file | no | the machine: engine, pump, motor, circuit, vehicle (`/**` in config/iha_machine.yaml, each key with unit and source) |\n"
            ));
        }
    }
    Ok(s)
}
