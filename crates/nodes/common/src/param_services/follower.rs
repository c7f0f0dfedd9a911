//! The power optimiser's view of the cruise controller's guard, followed
//! from its `/parameter_events`.

use super::store::ParamStore;
use anyhow::{anyhow, Result};
use std::collections::BTreeMap;
use wl_msgs::rcl_interfaces as rcl;
use wl_params::MachineConfig;

/// The cruise controller's `guard.*`, followed from its
/// `/parameter_events` by the power optimiser, which validates the
/// setpoints as the controller does: a run-time set of the controller's
/// limits holds for both halves at once. The values are checked as the
/// controller checked them (a [`ParamStore`] of its parameters from the
/// same files); one the files alone make invalid is refused and reported.
pub struct GuardFollower {
    node: String,
    store: ParamStore,
    /// The last announce of the followed node from a writer the core
    /// refused: a restarted controller's, followed once its predecessor's
    /// writer is lost and the lock passes to it.
    held: Option<(wl_node_core::Rx, rcl::ParameterEvent)>,
}

impl GuardFollower {
    /// Follows the controller in the node's own namespace.
    pub fn new(setup: &crate::NodeSetup) -> Result<Self> {
        const CONTROLLER: usize = 2;
        let name = wl_params::NODE_NAMES[CONTROLLER];
        let node = crate::RosArgs::expand(name, &setup.namespace);
        let mut fq = wl_params::NODE_NAMES.map(|n| format!("/{n}"));
        fq[CONTROLLER] = node.clone();
        let none = BTreeMap::new();
        let l = MachineConfig::from_files(&setup.files, &fq, [&none; 4])?;
        let params = l
            .nodes
            .get(CONTROLLER)
            .ok_or_else(|| anyhow!("no parameters for {name}"))?;
        let store = ParamStore::new(CONTROLLER, params, &l.config, &setup.files);
        Ok(Self {
            node,
            store,
            held: None,
        })
    }

    /// The followed node's fully qualified name.
    pub fn node(&self) -> &str {
        &self.node
    }

    /// An event off `/parameter_events`, received `rx`: followed by the
    /// optimiser `core` when it is the followed node's and comes from the
    /// writer the core locked onto (a forged one is refused and reported
    /// by the core).
    pub fn on_event(
        &mut self,
        core: &mut wl_node_core::optimizer::OptimizerCore,
        rx: wl_node_core::Rx,
        e: rcl::ParameterEvent,
    ) {
        if e.node != self.node {
            return;
        }
        if !core.admit_guard_event(rx) {
            if !e.new_parameters.is_empty() {
                self.held = Some((rx, e));
            }
            return;
        }
        if let Some(change) = self.apply(&e) {
            core.on_guard(rx, &self.node, change);
        }
    }

    /// Writers discovery reports gone, at `now`: the core's locks let them
    /// go, and a held announce is tried again (its writer may now take the
    /// lock).
    pub fn on_lost(
        &mut self,
        core: &mut wl_node_core::optimizer::OptimizerCore,
        lost: Vec<wl_node_core::SourceId>,
        now: std::time::Duration,
    ) {
        if lost.is_empty() {
            return;
        }
        for w in lost {
            core.on_writer_lost(w);
        }
        if let Some((rx, e)) = self.held.take() {
            self.on_event(core, wl_node_core::Rx { now, ..rx }, e);
        }
    }

    /// The controller's guard after `e`, when `e` is its event and declares
    /// or changes a `guard.*` key; `Err` with the reason when refused.
    pub fn apply(
        &mut self,
        e: &rcl::ParameterEvent,
    ) -> Option<Result<wl_control::GuardParams, String>> {
        if e.node != self.node {
            return None;
        }
        let guard: Vec<rcl::Parameter> = e
            .new_parameters
            .iter()
            .chain(&e.changed_parameters)
            .filter(|p| p.name.starts_with("guard."))
            .cloned()
            .collect();
        if guard.is_empty() {
            return None;
        }
        let o = self.store.set_atomically(&guard);
        Some(match o.results.iter().find(|r| !r.successful) {
            Some(r) => Err(r.reason.clone()),
            None => Ok(self.store.config.cruise.params.guard.clone()),
        })
    }
}
