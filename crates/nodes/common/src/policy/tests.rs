//! The policy's tests: the table's parties, each node's topics, the
//! file's round trip, SROS2's translation, refused policies.

use super::*;
use wl_msgs::topics::{self, nodes};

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
