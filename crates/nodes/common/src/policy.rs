//! SROS2 access-control policies: the policy file format (`<policy
//! version="0.2.0">`, enclaves of profiles of topics, services and
//! actions), its translation into a DDS Security permissions document (what
//! SROS2's `permissions.xsl` does), the governance document SROS2 writes,
//! and the node set's own policy, made from the topic table
//! (`wl_msgs::topics`) so that it cannot drift from what the nodes publish
//! and subscribe (`config/security/policy.xml` is its output).
//!
//! Pure text: no files, no DDS, no cryptography (the keystore is
//! `wheel-loader security`, which signs these documents).

use std::collections::BTreeSet;
use wl_msgs::topics::{self, nodes, Topic};

/// An enclave name that is not one, a policy file that is not one.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PolicyError {
    /// Not well-formed XML.
    #[error("{file}: not XML: {why}")]
    Xml {
        /// The file.
        file: String,
        /// The parser's message.
        why: String,
    },
    /// Well-formed, but not an SROS2 policy.
    #[error("{file}: {why}")]
    Shape {
        /// The file.
        file: String,
        /// What is wrong.
        why: String,
    },
    /// The policy has no enclave of that name.
    #[error("{file}: no enclave {enclave:?} in the policy (it has: {})", have.join(", "))]
    NoEnclave {
        /// The file.
        file: String,
        /// The enclave asked for.
        enclave: String,
        /// The enclaves it has.
        have: Vec<String>,
    },
}

/// `ALLOW` or `DENY`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verdict {
    /// Allowed.
    Allow,
    /// Denied.
    Deny,
}

/// What a rule is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `<topics publish=".." subscribe="..">`.
    Topics,
    /// `<services reply=".." request="..">`.
    Services,
    /// `<actions call=".." execute="..">`.
    Actions,
}

/// One `<topics>`, `<services>` or `<actions>` element of a profile.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rule {
    /// Topics, services or actions.
    pub kind: Kind,
    /// Attribute (`publish`, `subscribe`, `reply`, `request`, `call`,
    /// `execute`) and its verdict.
    pub access: Vec<(String, Verdict)>,
    /// The names, as written (absolute, relative to the profile's
    /// namespace, or `~/` for the node's private ones).
    pub names: Vec<String>,
}

/// One `<profile ns=".." node="..">`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Profile {
    /// Its namespace.
    pub ns: String,
    /// Its node's name.
    pub node: String,
    /// Its rules.
    pub rules: Vec<Rule>,
}

/// One `<enclave path="..">`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Enclave {
    /// The enclave (`/operator`).
    pub path: String,
    /// Its profiles.
    pub profiles: Vec<Profile>,
}

/// DDS topic names a grant allows or denies, sorted and once each.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Criteria {
    /// Topics written.
    pub publish: BTreeSet<String>,
    /// Topics read.
    pub subscribe: BTreeSet<String>,
}

impl Criteria {
    fn is_empty(&self) -> bool {
        self.publish.is_empty() && self.subscribe.is_empty()
    }
}

/// The fully qualified ROS name of `name` in `ns` for node `node` (the
/// XSL's rules: absolute as is, `~` the node's own, else in `ns`).
fn qualify(name: &str, ns: &str, node: &str) -> String {
    let ns = if ns.ends_with('/') {
        ns.to_string()
    } else {
        format!("{ns}/")
    };
    if name.starts_with('/') {
        name.to_string()
    } else if let Some(rest) = name.strip_prefix('~') {
        format!("{ns}{node}{rest}")
    } else {
        format!("{ns}{name}")
    }
}

impl Enclave {
    /// The DDS topics its profiles allow and deny (ROS 2's name mangling:
    /// `rt/` topics, `rq/…Request` and `rr/…Reply` service topics, and the
    /// five topics of an action).
    pub fn criteria(&self) -> (Criteria, Criteria) {
        let (mut allow, mut deny) = (Criteria::default(), Criteria::default());
        for p in &self.profiles {
            for r in &p.rules {
                for (attr, verdict) in &r.access {
                    let c = match verdict {
                        Verdict::Allow => &mut allow,
                        Verdict::Deny => &mut deny,
                    };
                    for n in &r.names {
                        let f = qualify(n, &p.ns, &p.node);
                        let (publish, subscribe) = mangle(r.kind, attr, &f);
                        c.publish.extend(publish);
                        c.subscribe.extend(subscribe);
                    }
                }
            }
        }
        (allow, deny)
    }
}

/// The DDS topics one access (`publish`, `request`, …) to `fqn` writes and reads.
fn mangle(kind: Kind, attr: &str, fqn: &str) -> (Vec<String>, Vec<String>) {
    let action_requests = || {
        ["cancel_goal", "get_result", "send_goal"]
            .map(|s| format!("rq{fqn}/_action/{s}Request"))
            .to_vec()
    };
    let action_replies = || {
        let mut v: Vec<String> = ["cancel_goal", "get_result", "send_goal"]
            .map(|s| format!("rr{fqn}/_action/{s}Reply"))
            .to_vec();
        v.push(format!("rt{fqn}/_action/feedback"));
        v.push(format!("rt{fqn}/_action/status"));
        v
    };
    match (kind, attr) {
        (Kind::Topics, "publish") => (vec![format!("rt{fqn}")], vec![]),
        (Kind::Topics, "subscribe") => (vec![], vec![format!("rt{fqn}")]),
        (Kind::Services, "request") => (
            vec![format!("rq{fqn}Request")],
            vec![format!("rr{fqn}Reply")],
        ),
        (Kind::Services, "reply") => (
            vec![format!("rr{fqn}Reply")],
            vec![format!("rq{fqn}Request")],
        ),
        (Kind::Actions, "call") => (action_requests(), action_replies()),
        (Kind::Actions, "execute") => (action_replies(), action_requests()),
        _ => (vec![], vec![]),
    }
}

/// The attributes each kind of rule may carry.
fn attributes(kind: Kind) -> [&'static str; 2] {
    match kind {
        Kind::Topics => ["publish", "subscribe"],
        Kind::Services => ["reply", "request"],
        Kind::Actions => ["call", "execute"],
    }
}

fn elements<'a, 'i>(n: roxmltree::Node<'a, 'i>) -> Vec<roxmltree::Node<'a, 'i>> {
    n.children().filter(|c| c.is_element()).collect()
}

/// Parses an SROS2 policy file (`file` names it in errors). XInclude
/// (`xi:include`) is not followed: such a policy is refused.
pub fn parse_policy(text: &str, file: &str) -> Result<Vec<Enclave>, PolicyError> {
    let shape = |why: String| PolicyError::Shape {
        file: file.into(),
        why,
    };
    let doc = roxmltree::Document::parse(text).map_err(|e| PolicyError::Xml {
        file: file.into(),
        why: e.to_string(),
    })?;
    let root = doc.root_element();
    if root.tag_name().name() != "policy" {
        return Err(shape(format!(
            "the root element is <{}>, not <policy>",
            root.tag_name().name()
        )));
    }
    let mut out = Vec::new();
    for e in elements(root) {
        if e.tag_name().name() == "include" {
            return Err(shape(
                "xi:include is not supported: put the included profiles in the file".into(),
            ));
        }
        if e.tag_name().name() != "enclaves" {
            return Err(shape(format!(
                "<{}> in <policy>: only <enclaves>",
                e.tag_name().name()
            )));
        }
        for enc in elements(e) {
            let path = enc
                .attribute("path")
                .filter(|_| enc.tag_name().name() == "enclave")
                .ok_or_else(|| shape("an <enclave> needs a path attribute".into()))?;
            if !crate::args::valid_namespace(path) {
                return Err(shape(format!(
                    "enclave path {path:?} is not an absolute name"
                )));
            }
            let mut profiles = Vec::new();
            for ps in elements(enc) {
                for p in elements(ps) {
                    if p.tag_name().name() != "profile" {
                        return Err(shape(format!(
                            "<{}> in <profiles>: only <profile>",
                            p.tag_name().name()
                        )));
                    }
                    let (Some(ns), Some(node)) = (p.attribute("ns"), p.attribute("node")) else {
                        return Err(shape(format!(
                            "enclave {path}: a <profile> needs ns and node attributes"
                        )));
                    };
                    let mut rules = Vec::new();
                    for r in elements(p) {
                        let (kind, item) = match r.tag_name().name() {
                            "topics" => (Kind::Topics, "topic"),
                            "services" => (Kind::Services, "service"),
                            "actions" => (Kind::Actions, "action"),
                            other => {
                                return Err(shape(format!(
                                    "enclave {path}: <{other}> in a profile (topics, services, actions)"
                                )))
                            }
                        };
                        let mut access = Vec::new();
                        for a in r.attributes() {
                            if !attributes(kind).contains(&a.name()) {
                                return Err(shape(format!(
                                    "enclave {path}: attribute {} on <{}>",
                                    a.name(),
                                    r.tag_name().name()
                                )));
                            }
                            let v = match a.value() {
                                "ALLOW" => Verdict::Allow,
                                "DENY" => Verdict::Deny,
                                v => {
                                    return Err(shape(format!(
                                        "enclave {path}: {}={v:?}, not ALLOW or DENY",
                                        a.name()
                                    )))
                                }
                            };
                            access.push((a.name().to_string(), v));
                        }
                        let names = elements(r)
                            .into_iter()
                            .filter(|n| n.tag_name().name() == item)
                            .map(|n| n.text().unwrap_or("").trim().to_string())
                            .collect();
                        rules.push(Rule {
                            kind,
                            access,
                            names,
                        });
                    }
                    profiles.push(Profile {
                        ns: ns.into(),
                        node: node.into(),
                        rules,
                    });
                }
            }
            out.push(Enclave {
                path: path.into(),
                profiles,
            });
        }
    }
    Ok(out)
}

/// The enclave `name` of a parsed policy.
pub fn find_enclave(policy: &[Enclave], name: &str, file: &str) -> Result<Enclave, PolicyError> {
    policy
        .iter()
        .find(|e| e.path == name)
        .cloned()
        .ok_or_else(|| PolicyError::NoEnclave {
            file: file.into(),
            enclave: name.into(),
            have: policy.iter().map(|e| e.path.clone()).collect(),
        })
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn domains(domain: u16) -> String {
    format!("        <domains>\n          <id>{domain}</id>\n        </domains>\n")
}

fn rule_xml(tag: &str, c: &Criteria, domain: u16) -> String {
    let mut s = format!("      <{tag}>\n{}", domains(domain));
    for (what, set) in [("publish", &c.publish), ("subscribe", &c.subscribe)] {
        if set.is_empty() {
            continue;
        }
        s.push_str(&format!("        <{what}>\n          <topics>\n"));
        for t in set {
            s.push_str(&format!("            <topic>{}</topic>\n", escape(t)));
        }
        s.push_str(&format!("          </topics>\n        </{what}>\n"));
    }
    s.push_str(&format!("      </{tag}>\n"));
    s
}

/// Validity of a grant: ISO 8601 UTC times (`2026-12-17T00:00:00`), the
/// certificate's own.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Validity {
    /// Not before.
    pub not_before: String,
    /// Not after.
    pub not_after: String,
}

/// The DDS permissions document of `enclave` on `domain` (SROS2's form: one
/// grant whose subject is `CN=<enclave>`, the deny rule first, then the
/// allow rule, then `ros_discovery_info` for the ROS graph, default DENY).
pub fn permissions_xml(enclave: &Enclave, domain: u16, validity: &Validity) -> String {
    let (allow, deny) = enclave.criteria();
    let name = escape(&enclave.path);
    let mut s = String::from(
        "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n  <permissions>\n",
    );
    s.push_str(&format!(
        "    <grant name=\"{name}\">\n      <subject_name>CN={name}</subject_name>\n      <validity>\n        <not_before>{}</not_before>\n        <not_after>{}</not_after>\n      </validity>\n",
        validity.not_before, validity.not_after
    ));
    if !deny.is_empty() {
        s.push_str(&rule_xml("deny_rule", &deny, domain));
    }
    if !allow.is_empty() {
        s.push_str(&rule_xml("allow_rule", &allow, domain));
    }
    let discovery: BTreeSet<String> = ["ros_discovery_info".to_string()].into();
    let graph = Criteria {
        publish: discovery.clone(),
        subscribe: discovery,
    };
    s.push_str(&rule_xml("allow_rule", &graph, domain));
    s.push_str("      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n");
    s
}

/// SROS2's default governance on `domain`: unauthenticated participants
/// refused, join and every topic under access control, discovery and
/// liveliness encrypted, RTPS messages signed, every topic's data and
/// metadata encrypted.
pub fn governance_xml(domain: u16) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id>{domain}</id>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#
    )
}

/// SROS2's default policy for a new enclave: every topic, service and
/// action allowed (`create-enclave` writes it; `create-permission` narrows it).
pub fn allow_all(enclave: &str) -> Enclave {
    let all = |kind, attrs: [&str; 2], name: &str| Rule {
        kind,
        access: attrs
            .iter()
            .map(|a| (a.to_string(), Verdict::Allow))
            .collect(),
        names: vec![name.into()],
    };
    Enclave {
        path: enclave.into(),
        profiles: vec![Profile {
            ns: "/".into(),
            node: "default".into(),
            rules: vec![
                all(Kind::Topics, ["publish", "subscribe"], "/*"),
                all(Kind::Services, ["reply", "request"], "/*"),
                all(Kind::Actions, ["call", "execute"], "/*"),
            ],
        }],
    }
}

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

/// A policy as an SROS2 policy file.
pub fn policy_xml(policy: &[Enclave], comment: &str) -> String {
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- {} -->\n<policy version=\"0.2.0\">\n  <enclaves>\n",
        comment.replace("--", "- -")
    );
    for e in policy {
        s.push_str(&format!(
            "    <enclave path=\"{}\">\n      <profiles>\n",
            escape(&e.path)
        ));
        for p in &e.profiles {
            s.push_str(&format!(
                "        <profile ns=\"{}\" node=\"{}\">\n",
                escape(&p.ns),
                escape(&p.node)
            ));
            for r in &p.rules {
                let (tag, item) = match r.kind {
                    Kind::Topics => ("topics", "topic"),
                    Kind::Services => ("services", "service"),
                    Kind::Actions => ("actions", "action"),
                };
                let attrs: String = r
                    .access
                    .iter()
                    .map(|(a, v)| {
                        format!(
                            " {a}=\"{}\"",
                            match v {
                                Verdict::Allow => "ALLOW",
                                Verdict::Deny => "DENY",
                            }
                        )
                    })
                    .collect();
                s.push_str(&format!("          <{tag}{attrs}>\n"));
                for n in &r.names {
                    s.push_str(&format!("            <{item}>{}</{item}>\n", escape(n)));
                }
                s.push_str(&format!("          </{tag}>\n"));
            }
            s.push_str("        </profile>\n");
        }
        s.push_str("      </profiles>\n    </enclave>\n");
    }
    s.push_str("  </enclaves>\n</policy>\n");
    s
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

#[cfg(test)]
mod tests {
    use super::*;

    fn enclave<'a>(p: &'a [Enclave], name: &str) -> &'a Enclave {
        p.iter().find(|e| e.path == name).expect(name)
    }

    #[test]
    fn every_publisher_and_subscriber_of_the_table_is_a_party_of_the_policy() {
        for t in topics::TOPICS {
            assert!(
                parties(t.publisher).is_some(),
                "{}: {}",
                t.name,
                t.publisher
            );
            for s in t.subscribers {
                assert!(parties(s).is_some(), "{}: {s}", t.name);
            }
        }
        assert_eq!(parties("nobody"), None);
    }

    #[test]
    fn each_node_gets_exactly_the_topics_the_table_gives_it() {
        let p = node_set_policy();
        let (allow, deny) = enclave(&p, "/plant_sim").criteria();
        assert!(deny.is_empty());
        assert!(allow.publish.contains("rt/joint_states"));
        assert!(allow.publish.contains("rt/odom"));
        assert!(allow.publish.contains("rt/parameter_events"));
        assert!(allow.publish.contains("rr/plant_sim/set_parametersReply"));
        assert!(allow
            .subscribe
            .contains("rq/plant_sim/set_parametersRequest"));
        assert!(allow.subscribe.contains("rt/cruise_controller/command"));
        assert!(allow.subscribe.contains("rt/cmd_vel"));
        // The plant may not command itself, nor write another node's topic.
        assert!(!allow.publish.contains("rt/cruise_controller/command"));
        assert!(!allow.publish.contains("rt/imu"));
        let (allow, _) = enclave(&p, "/cruise_controller").criteria();
        assert!(allow.publish.contains("rt/cruise_controller/command"));
        assert!(!allow.publish.contains("rt/cmd_vel"));
        assert!(!allow.publish.contains("rt/power_optimizer/command"));
        for t in topics::TOPICS {
            let writes = allow.publish.contains(&format!("rt{}", t.name));
            let should = t.publisher == nodes::CRUISE_CONTROLLER || t.publisher == "every node";
            assert_eq!(writes, should, "{}", t.name);
        }
    }

    #[test]
    fn the_operator_drives_the_recorder_only_reads() {
        let p = node_set_policy();
        let (op, _) = enclave(&p, OPERATOR).criteria();
        assert!(op.publish.contains("rt/cmd_vel"));
        assert!(!op.publish.iter().any(|t| t.ends_with("/command")));
        let (rec, _) = enclave(&p, RECORDER).criteria();
        assert_eq!(
            rec.publish.iter().collect::<Vec<_>>(),
            ["rt/parameter_events"],
            "ros2-client's node writes its parameter events"
        );
        for t in topics::TOPICS {
            assert!(
                rec.subscribe.contains(&format!("rt{}", t.name)),
                "{}",
                t.name
            );
        }
        let (launch, _) = enclave(&p, LAUNCH).criteria();
        assert!(launch.publish.contains("rt/cmd_vel"));
        assert!(launch.subscribe.contains("rt/plant_sim/sample"));
        assert!(!launch.publish.iter().any(|t| t.ends_with("/command")));
    }

    #[test]
    fn a_namespaced_machine_gets_its_topics_there_and_the_global_ones_as_they_are() {
        let p = node_set_policy_in("/loader1");
        let (allow, _) = enclave(&p, "/plant_sim").criteria();
        assert!(allow.publish.contains("rt/loader1/joint_states"));
        assert!(allow.publish.contains("rt/parameter_events"));
        assert!(allow
            .publish
            .contains("rr/loader1/plant_sim/set_parametersReply"));
        assert!(!allow.publish.contains("rt/joint_states"));
    }

    #[test]
    fn the_policy_file_parses_back_into_the_same_policy() {
        let p = node_set_policy();
        let back = parse_policy(&node_set_policy_xml(), "policy.xml").unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn permissions_are_sros2s_translation() {
        let text = r#"<policy version="0.2.0"><enclaves>
            <enclave path="/talker_listener/talker"><profiles>
              <profile ns="/ns" node="talker">
                <topics publish="ALLOW"><topic>chatter</topic><topic>/abs</topic></topics>
                <topics subscribe="DENY"><topic>~/private</topic></topics>
                <services request="ALLOW"><service>add</service></services>
              </profile>
            </profiles></enclave></enclaves></policy>"#;
        let pol = parse_policy(text, "t.xml").unwrap();
        let e = find_enclave(&pol, "/talker_listener/talker", "t.xml").unwrap();
        let v = Validity {
            not_before: "2026-12-17T00:00:00".into(),
            not_after: "2036-12-15T00:00:00".into(),
        };
        let x = permissions_xml(&e, 7, &v);
        assert!(x.contains("<subject_name>CN=/talker_listener/talker</subject_name>"));
        let deny_at = x.find("<deny_rule>").unwrap();
        let allow_at = x.find("<allow_rule>").unwrap();
        assert!(deny_at < allow_at, "deny first, as SROS2");
        assert!(x[deny_at..allow_at].contains("<topic>rt/ns/talker/private</topic>"));
        for t in [
            "rt/ns/chatter",
            "rt/abs",
            "rq/ns/addRequest",
            "rr/ns/addReply",
        ] {
            assert!(
                x[allow_at..].contains(&format!("<topic>{t}</topic>")),
                "{t}"
            );
        }
        assert!(x.contains("<id>7</id>") && x.contains("<default>DENY</default>"));
        assert!(x.contains("<topic>ros_discovery_info</topic>"));
        let err = find_enclave(&pol, "/nope", "t.xml")
            .unwrap_err()
            .to_string();
        assert!(err.contains("/talker_listener/talker"), "{err}");
    }

    #[test]
    fn bad_policies_are_refused_with_a_reason() {
        for (text, needle) in [
            ("<policy", "not XML"),
            ("<dds/>", "not <policy>"),
            (
                r#"<policy><enclaves><enclave path="rel"/></enclaves></policy>"#,
                "absolute",
            ),
            (
                r#"<policy><enclaves><enclave path="/a"><profiles><profile ns="/" node="n"><topics publish="MAYBE"><topic>x</topic></topics></profile></profiles></enclave></enclaves></policy>"#,
                "not ALLOW or DENY",
            ),
            (
                r#"<policy><enclaves><enclave path="/a"><profiles><profile ns="/" node="n"><topics reply="ALLOW"><topic>x</topic></topics></profile></profiles></enclave></enclaves></policy>"#,
                "attribute reply",
            ),
            (
                r#"<policy xmlns:xi="http://www.w3.org/2001/XInclude"><xi:include href="x.xml"/></policy>"#,
                "xi:include",
            ),
        ] {
            let e = parse_policy(text, "p.xml").unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
