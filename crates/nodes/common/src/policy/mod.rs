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

mod file;
mod node_set;
mod permissions;
#[cfg(test)]
mod tests;

pub use file::{find_enclave, parse_policy, policy_xml};
pub use node_set::{
    node_set_policy, node_set_policy_in, node_set_policy_xml, node_set_policy_xml_in, parties,
    CONTAINER, LAUNCH, OPERATOR, PARAMETER_SERVICES, RECORDER,
};
pub use permissions::{governance_xml, permissions_xml, Validity};

use std::collections::BTreeSet;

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

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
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
