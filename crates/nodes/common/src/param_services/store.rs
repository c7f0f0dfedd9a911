//! A node's declared parameters: their descriptors, the validated
//! configuration they make, and the sets that change them (no DDS).

use super::value::{float_range, from_msg, normalised, range_text, to_msg, type_code, type_label};
use std::collections::BTreeMap;
use wl_msgs::rcl_interfaces::{self as rcl, parameter_type as pt};
use wl_params::{Entry, MachineConfig, Origin, ParamFile, ParamValue, Spec};

/// Keys no node may change while running (prefixes end in `.`).
const READ_ONLY: [&str; 14] = [
    "machine.",
    "gain_check.",
    "foreign_publishers",
    "stamp_ahead_s",
    "stamp_back_s",
    "period_s",
    "step_s",
    "model",
    "use_sim_time",
    "lockstep",
    "lockstep_operator",
    "parameter_service_mapping",
    "reference_",
    "seed",
];

/// Why each read-only key is.
fn read_only_reason(name: &str) -> &'static str {
    if name.starts_with("machine.") || name == "model" {
        "the machine is fixed while running (restart with -p)"
    } else if name.starts_with("gain_check.") {
        "derived from the machine: the plants the gain stability check closes the loop on (restart with -p)"
    } else if name == "foreign_publishers" {
        "who may drive the node is fixed while running: a set could not refuse the sender itself (restart with -p)"
    } else if name.starts_with("reference_") {
        "the optimiser and the controller shape the same reference from it (restart with -p)"
    } else {
        "set at start-up (restart with -p)"
    }
}

fn is_read_only(name: &str) -> bool {
    READ_ONLY.iter().any(|p| {
        if p.ends_with('.') || p.ends_with('_') {
            name.starts_with(p)
        } else {
            name == *p
        }
    })
}

/// A node's declared parameters, their descriptors and the validated
/// configuration they make.
#[derive(Debug, Clone)]
pub struct ParamStore {
    pub(super) index: usize,
    entries: BTreeMap<String, Entry>,
    pub(super) descriptors: BTreeMap<String, rcl::ParameterDescriptor>,
    pub(super) config: MachineConfig,
    validations: u64,
}

/// What a set did.
#[derive(Debug, Clone, PartialEq)]
pub struct SetOutcome {
    /// One result per requested parameter (atomic: one for all).
    pub results: Vec<rcl::SetParametersResult>,
    /// The parameters that changed, with their new values.
    pub changed: Vec<rcl::Parameter>,
}

impl ParamStore {
    /// The parameters of node `index` (`wl_params::NODE_NAMES` order) as
    /// loaded, described from the comments of `files`.
    pub fn new(
        index: usize,
        params: &wl_params::NodeParams,
        config: &MachineConfig,
        files: &[ParamFile],
    ) -> Self {
        let mut entries = BTreeMap::new();
        let mut descriptors = BTreeMap::new();
        for (name, e) in &params.entries {
            let spec = params.specs.get(name);
            let value = normalised(&e.value, spec);
            let description = e
                .origin
                .line
                .and_then(|l| {
                    files
                        .iter()
                        .rev()
                        .find(|f| f.path == e.origin.file)
                        .and_then(|f| f.comment_for(l))
                })
                .unwrap_or_default();
            let mut d = rcl::ParameterDescriptor {
                name: name.clone(),
                type_: type_code(&value),
                description,
                read_only: is_read_only(name),
                ..rcl::ParameterDescriptor::default()
            };
            let mut constraints = Vec::new();
            match spec {
                Some(Spec::Double(r)) => {
                    d.floating_point_range = float_range(r);
                    constraints.push(range_text(r));
                }
                Some(Spec::DoubleArray { range, len }) => {
                    constraints.push(format!("every element {}", range_text(range)));
                    if let Some(n) = len {
                        constraints.push(format!("{n} elements"));
                    }
                }
                Some(Spec::Integer { lo, hi }) => {
                    d.integer_range = vec![rcl::IntegerRange {
                        from_value: *lo,
                        to_value: *hi,
                        step: 1,
                    }];
                    constraints.push(format!("in [{lo}, {hi}]"));
                }
                Some(Spec::Choice(options)) => {
                    constraints.push(format!("one of {}", options.join(", ")));
                }
                Some(Spec::Bool | Spec::String) | None => {}
            }
            if name.starts_with("regions.") && name.contains("motor_speed_") {
                constraints.push(
                    "bands low, intermediate, high contiguous from 0 (each max = the next min)"
                        .into(),
                );
            }
            if name.starts_with("regions.")
                && ["kp_per_mps", "ti_s", "td_s", "tf_s"]
                    .iter()
                    .any(|g| name.ends_with(g))
            {
                constraints.push(format!(
                    "rule gain-stability: the region's closed loop on its linearised plant (gain_check.*) stable with at least {} dB gain margin",
                    wl_control::stability::MIN_GAIN_MARGIN_DB
                ));
            }
            if d.read_only {
                constraints.push(format!("read-only: {}", read_only_reason(name)));
            }
            d.additional_constraints = constraints.join("; ");
            descriptors.insert(name.clone(), d);
            entries.insert(
                name.clone(),
                Entry {
                    value,
                    origin: e.origin.clone(),
                },
            );
        }
        Self {
            index,
            entries,
            descriptors,
            config: config.clone(),
            validations: 0,
        }
    }

    /// The configuration the current values make.
    pub fn config(&self) -> &MachineConfig {
        &self.config
    }

    /// The current value of `name`.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.entries.get(name).map(|e| &e.value)
    }

    /// Every parameter, as `/parameter_events` announces a new node.
    pub fn all(&self) -> Vec<rcl::Parameter> {
        self.entries
            .iter()
            .map(|(n, e)| rcl::Parameter {
                name: n.clone(),
                value: to_msg(&e.value),
            })
            .collect()
    }

    /// `get_parameters`: unknown names give a NOT_SET value, as rclcpp does.
    pub fn get_parameters(&self, names: &[String]) -> Vec<rcl::ParameterValue> {
        names
            .iter()
            .map(|n| self.get(n).map(to_msg).unwrap_or_default())
            .collect()
    }

    /// `get_parameter_types`.
    pub fn get_types(&self, names: &[String]) -> Vec<u8> {
        names
            .iter()
            .map(|n| self.get(n).map_or(pt::NOT_SET, type_code))
            .collect()
    }

    /// `describe_parameters`: unknown names are described as not set.
    pub fn describe(&self, names: &[String]) -> Vec<rcl::ParameterDescriptor> {
        names
            .iter()
            .map(|n| {
                self.descriptors
                    .get(n)
                    .cloned()
                    .unwrap_or_else(|| rcl::ParameterDescriptor {
                        name: n.clone(),
                        ..rcl::ParameterDescriptor::default()
                    })
            })
            .collect()
    }

    /// `list_parameters`, with rclcpp's prefix and depth rules (depth 0 =
    /// any; a name's depth is its number of `.`-separated levels below the prefix).
    pub fn list(&self, prefixes: &[String], depth: u64) -> rcl::ListParametersResult {
        let mut names = Vec::new();
        let mut found_prefixes: Vec<String> = Vec::new();
        for name in self.entries.keys() {
            let levels = |rest: &str| rest.matches('.').count() as u64 + 1;
            let ok = if prefixes.is_empty() {
                depth == rcl::DEPTH_RECURSIVE || levels(name) <= depth
            } else {
                prefixes.iter().any(|p| {
                    name == p
                        || name.strip_prefix(&format!("{p}.")).is_some_and(|rest| {
                            depth == rcl::DEPTH_RECURSIVE || levels(rest) <= depth
                        })
                })
            };
            if ok {
                names.push(name.clone());
                if let Some((pre, _)) = name.rsplit_once('.') {
                    if !found_prefixes.iter().any(|p| p == pre) {
                        found_prefixes.push(pre.to_string());
                    }
                }
            }
        }
        rcl::ListParametersResult {
            names,
            prefixes: found_prefixes,
        }
    }

    /// The checks of one parameter on its own: declared, writable, same type.
    fn check_one(&self, p: &rcl::Parameter) -> Result<ParamValue, String> {
        let Some(d) = self.descriptors.get(&p.name) else {
            return Err(format!("parameter '{}' is not declared", p.name));
        };
        if d.read_only {
            return Err(format!(
                "parameter '{}' is read-only: {}",
                p.name,
                read_only_reason(&p.name)
            ));
        }
        let Some(v) = from_msg(&p.value) else {
            return Err(format!(
                "parameter '{}' cannot be set to {} (undeclaring is not allowed)",
                p.name,
                type_label(p.value.type_)
            ));
        };
        if type_code(&v) != d.type_ {
            return Err(format!(
                "wrong parameter type: '{}' is {}, setting it to {} is not allowed",
                p.name,
                type_label(d.type_),
                type_label(p.value.type_)
            ));
        }
        Ok(v)
    }

    /// How many whole-configuration checks the sets have cost so far.
    pub fn validations(&self) -> u64 {
        self.validations
    }

    /// The configuration with `changes` applied, checked as a whole. Values
    /// equal to the ones in force change nothing and need no check (the
    /// configuration in force is valid): a flood of such sets, or the
    /// optimiser following the controller's events of them, costs no
    /// validation (a few ms each in a debug build, in the node's loop).
    fn try_apply(
        &mut self,
        changes: &[(String, ParamValue)],
    ) -> Result<(BTreeMap<String, Entry>, MachineConfig), String> {
        let entries = &self.entries;
        if changes
            .iter()
            .all(|(name, v)| entries.get(name).is_some_and(|e| e.value == *v))
        {
            return Ok((entries.clone(), self.config.clone()));
        }
        self.validations += 1;
        let mut next = self.entries.clone();
        for (name, v) in changes {
            next.insert(
                name.clone(),
                Entry {
                    value: v.clone(),
                    origin: Origin {
                        file: "<set_parameters>".into(),
                        line: None,
                    },
                },
            );
        }
        let config = self
            .config
            .with_node(self.index, &next, "<set_parameters>")
            .map_err(|e| e.to_string())?;
        Ok((next, config))
    }

    fn commit(&mut self, entries: BTreeMap<String, Entry>, config: MachineConfig) {
        self.entries = entries;
        self.config = config;
    }

    fn changed(changes: &[(String, ParamValue)]) -> Vec<rcl::Parameter> {
        changes
            .iter()
            .map(|(n, v)| rcl::Parameter {
                name: n.clone(),
                value: to_msg(v),
            })
            .collect()
    }

    /// `set_parameters_atomically`: every parameter checked, then the whole
    /// configuration; all applied or none.
    pub fn set_atomically(&mut self, params: &[rcl::Parameter]) -> SetOutcome {
        let fail = |reason: String| SetOutcome {
            results: vec![rcl::SetParametersResult {
                successful: false,
                reason,
            }],
            changed: Vec::new(),
        };
        let mut changes = Vec::new();
        for p in params {
            match self.check_one(p) {
                Ok(v) => changes.push((p.name.clone(), v)),
                Err(why) => return fail(why),
            }
        }
        match self.try_apply(&changes) {
            Ok((entries, config)) => {
                self.commit(entries, config);
                SetOutcome {
                    results: vec![rcl::SetParametersResult {
                        successful: true,
                        reason: String::new(),
                    }],
                    changed: Self::changed(&changes),
                }
            }
            Err(why) => fail(why),
        }
    }

    /// `set_parameters`: one result per parameter, in order, each applied
    /// on top of the ones before it if the configuration stays valid
    /// (rclcpp's semantics; never an inconsistent configuration).
    pub fn set(&mut self, params: &[rcl::Parameter]) -> SetOutcome {
        let mut results = Vec::new();
        let mut applied = Vec::new();
        for p in params {
            let r = self.check_one(p).and_then(|v| {
                let change = [(p.name.clone(), v)];
                let (entries, config) = self.try_apply(&change)?;
                self.commit(entries, config);
                applied.extend(change);
                Ok(())
            });
            results.push(rcl::SetParametersResult {
                successful: r.is_ok(),
                reason: r.err().unwrap_or_default(),
            });
        }
        SetOutcome {
            results,
            changed: Self::changed(&applied),
        }
    }
}
