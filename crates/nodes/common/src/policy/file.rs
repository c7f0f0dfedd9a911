//! The SROS2 policy file (`<policy version="0.2.0">`), read and written.

use super::{escape, Enclave, Kind, PolicyError, Profile, Rule, Verdict};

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
