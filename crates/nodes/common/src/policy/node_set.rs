//! The node set's own policy, made from the topic table
//! (`wl_msgs::topics`), so it cannot drift from what the nodes publish and
//! subscribe; the enclaves of the launcher, an operator, the recorder and
//! the composed container.

use super::{policy_xml, Enclave, Kind, Profile, Rule, Verdict};
use wl_msgs::topics::{self, nodes, Topic};

/// The enclave of the launcher's own node (drives `/cmd_vel`, records a scenario).
pub const LAUNCH: &str = "/launch";
/// The enclave of an operator: may drive `/cmd_vel`, and read.
pub const OPERATOR: &str = "/operator";
/// The enclave of `wheel-loader record`: may only read.
pub const RECORDER: &str = "/recorder";
/// The enclave of `launch --composed` (the four nodes in one process).
pub const CONTAINER: &str = "/node_container";

/// The parameter services every node of the set serves (`crate::param_services`,
/// rcl_interfaces' six), relative to the node (`~/`).
pub const PARAMETER_SERVICES: [&str; 6] = [
    "get_parameters",
    "get_parameter_types",
    "set_parameters",
    "set_parameters_atomically",
    "list_parameters",
    "describe_parameters",
];

/// The node names of the topic table's publisher or subscriber entry `who`
/// (`every node`, a node, the user, the launcher's recorder); `None` for an
/// entry this policy does not know (a test holds the table to this).
pub fn parties(who: &str) -> Option<Vec<&'static str>> {
    Some(match who {
        "every node" | "nodes with use_sim_time" => nodes::ALL.to_vec(),
        nodes::USER => vec!["operator", "launch"],
        nodes::RECORDER => vec!["launch"],
        n => vec![*nodes::ALL.iter().find(|a| **a == n)?],
    })
}

/// The topics the table gives `node` to write and to read.
fn table_topics(node: &str) -> (Vec<Topic>, Vec<Topic>) {
    let has = |who: &str| parties(who).is_some_and(|p| p.contains(&node));
    let publish = topics::TOPICS
        .iter()
        .filter(|t| has(t.publisher))
        .copied()
        .collect();
    let subscribe = topics::TOPICS
        .iter()
        .filter(|t| t.subscribers.iter().any(|s| has(s)))
        .copied()
        .collect();
    (publish, subscribe)
}

/// What every ros2-client node writes whatever it does (its parameter
/// events; `/rosout` unless disabled): an enclave without them cannot
/// create a node (docs/safety.md "DDS Security").
const EVERY_NODE_WRITES: [&str; 2] = ["/parameter_events", "/rosout"];

fn profile(ns: &str, node: &str, publish: &[&str], subscribe: &[&str], services: bool) -> Profile {
    let topics = |attr: &str, names: &[&str]| Rule {
        kind: Kind::Topics,
        access: vec![(attr.into(), Verdict::Allow)],
        names: names.iter().map(|n| n.to_string()).collect(),
    };
    let mut rules = Vec::new();
    if !publish.is_empty() {
        rules.push(topics("publish", publish));
    }
    if !subscribe.is_empty() {
        rules.push(topics("subscribe", subscribe));
    }
    if services {
        rules.push(Rule {
            kind: Kind::Services,
            access: vec![("reply".into(), Verdict::Allow)],
            names: PARAMETER_SERVICES
                .iter()
                .map(|s| format!("~/{s}"))
                .collect(),
        });
    }
    Profile {
        ns: ns.into(),
        node: node.into(),
        rules,
    }
}

/// Topic names as the nodes declare them: relative unless global, so that
/// the profile's namespace places them.
fn declared(t: &[Topic]) -> Vec<&'static str> {
    t.iter().map(|t| t.declared_name()).collect()
}

/// The profile of the node set's `node` in `ns`: exactly the table's
/// topics, its parameter services.
fn node_profile(ns: &str, node: &str) -> Profile {
    let (publish, subscribe) = table_topics(node);
    profile(ns, node, &declared(&publish), &declared(&subscribe), true)
}

/// Every topic of the table: what a reader of the whole graph may read.
fn all_topics() -> Vec<&'static str> {
    declared(&topics::TOPICS)
}

/// The node set's policy, from the topic table: an enclave per node
/// (`/plant_sim`, …) with exactly its topics and its parameter services;
/// `/node_container` with the four; `/launch`, the launcher's node (what
/// the table gives the user and the recorder); `/operator`, which may
/// drive `/cmd_vel` and read every topic; `/recorder`, which may read
/// every topic and write only what ros2-client's node itself writes.
pub fn node_set_policy() -> Vec<Enclave> {
    node_set_policy_in("/")
}

/// [`node_set_policy`] for a machine in the namespace `ns` (`launch
/// --namespace /loader1`): its topics and services there, the global ones
/// where they are.
pub fn node_set_policy_in(ns: &str) -> Vec<Enclave> {
    let mut out: Vec<Enclave> = nodes::ALL
        .iter()
        .map(|n| Enclave {
            path: format!("/{n}"),
            profiles: vec![node_profile(ns, n)],
        })
        .collect();
    out.push(Enclave {
        path: CONTAINER.into(),
        profiles: nodes::ALL.iter().map(|n| node_profile(ns, n)).collect(),
    });
    let (publish, subscribe) = table_topics("launch");
    let mut publish = declared(&publish);
    publish.extend(EVERY_NODE_WRITES);
    out.push(Enclave {
        path: LAUNCH.into(),
        profiles: vec![profile(
            ns,
            "launch",
            &publish,
            &declared(&subscribe),
            false,
        )],
    });
    let (publish, _) = table_topics("operator");
    let mut publish = declared(&publish);
    publish.extend(EVERY_NODE_WRITES);
    out.push(Enclave {
        path: OPERATOR.into(),
        profiles: vec![profile(ns, "operator", &publish, &all_topics(), false)],
    });
    out.push(Enclave {
        path: RECORDER.into(),
        profiles: vec![profile(
            ns,
            "wheel_loader_record",
            &EVERY_NODE_WRITES[..1],
            &all_topics(),
            false,
        )],
    });
    out
}

/// `config/security/policy.xml`: [`node_set_policy`] as a file.
pub fn node_set_policy_xml() -> String {
    node_set_policy_xml_in("/")
}

/// [`node_set_policy_in`] as a file.
pub fn node_set_policy_xml_in(ns: &str) -> String {
    policy_xml(
        &node_set_policy_in(ns),
        "The node set's DDS Security policy, generated from the topic table (wl_msgs::topics) by scripts/reference-docs.sh: do not edit by hand. Read docs/safety.md, DDS Security.",
    )
}
