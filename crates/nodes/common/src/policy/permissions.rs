//! A policy's enclave as a DDS Security permissions document (SROS2's
//! `permissions.xsl`), and SROS2's default governance document.

use super::{escape, Criteria, Enclave};
use std::collections::BTreeSet;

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
