//! The `wheel-loader` command as a user runs it.

use crate::util::root;
use std::process::Command;

fn wheel_loader() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wheel-loader"));
    c.current_dir(root());
    c
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("wl-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn simulate_writes_trace_summary_and_plots() {
    let out = scratch("sim");
    let st = wheel_loader()
        .args(["simulate", "config/scenarios/turn.yaml", "--quiet", "--out"])
        .arg(&out)
        .status()
        .expect("runs");
    assert!(st.success());
    let csv = std::fs::read_to_string(out.join("trace.csv")).expect("trace.csv");
    let header: Vec<&str> = csv.lines().next().expect("header").split(',').collect();
    for col in [
        "t_s",
        "speed_mps",
        "setpoint_mps",
        "engine_speed_rad_s",
        "stroke",
        "dp_pa",
        "pitch_rad",
        "wheel_front_left_rad_s",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    // 30 s at the default 10 ms output period.
    assert_eq!(csv.lines().count(), 1 + 3000);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(summary["scenario"], "turn");
    assert!(summary["distance_m"].as_f64().is_some_and(|d| d > 10.0));
    for svg in [
        "overview", "speed", "pressure", "stroke", "engine", "wheels",
    ] {
        let text = std::fs::read_to_string(out.join(format!("plots/{svg}.svg"))).expect("svg");
        assert!(
            text.starts_with("<svg") || text.starts_with("<?xml"),
            "{svg}.svg is not SVG"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_scenario_exits_2_naming_file_and_key() {
    let dir = scratch("bad");
    std::fs::create_dir_all(&dir).expect("dir");
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "name: bad\nduration_s: 10\nterrain:\n  segments:\n    - {length_m: -5, slope_deg: 3}\nsetpoint: [{t_s: 0, speed_kmh: 5}]\n").expect("write");
    let o = wheel_loader()
        .args(["simulate", "--quiet", "--out"])
        .arg(dir.join("o"))
        .arg(&bad)
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.yaml") && err.contains("terrain.segments[0].length_m"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A bad `--model` or `--mode` is refused before anything runs, naming the
/// option and listing the names it takes (clap's `ValueEnum` over the
/// model's and mode's own names); a valid one goes through.
#[test]
fn a_bad_model_or_mode_exits_2_listing_the_values_it_takes() {
    let out = scratch("badvalue");
    let refused = |args: &[&str]| {
        let o = wheel_loader().args(args).output().expect("runs");
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(!out.exists(), "{args:?} wrote outputs");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let scn = "config/scenarios/ramp_10deg.yaml";
    let o = out.to_str().expect("utf-8 path");
    let err = refused(&["simulate", scn, "--out", o, "--model", "fast"]);
    assert!(
        err.contains("invalid value 'fast' for '--model <MODEL>'")
            && err.contains("[possible values: simplified, elaborated]"),
        "{err}"
    );
    let err = refused(&["compare", scn, "--out", o, "--modes", "feedback,cruise"]);
    assert!(
        err.contains("invalid value 'cruise'")
            && err
                .contains("[possible values: fixed, open_loop, feedback, feedback_ff, predictive]"),
        "{err}"
    );
    // `fixed` has no controller: the node set does not take it.
    let err = refused(&["launch", "--mode", "fixed"]);
    assert!(
        err.contains("invalid value 'fixed' for '--mode <MODE>'")
            && err.contains("[possible values: open_loop, feedback, feedback_ff, predictive]"),
        "{err}"
    );
    let ok = wheel_loader()
        .args([
            "simulate",
            scn,
            "--quiet",
            "--out",
            o,
            "--model",
            "elaborated",
            "--mode",
            "open_loop",
        ])
        .output()
        .expect("runs");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).expect("summary");
    assert!(
        summary.contains("\"model\": \"elaborated\"")
            && summary.contains("\"mode\": \"open_loop\""),
        "{summary}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_parameter_file_exits_2_naming_line_and_key() {
    let dir = scratch("badparams");
    std::fs::create_dir_all(&dir).expect("dir");
    let text = std::fs::read_to_string(root().join("config/iha_machine.yaml"))
        .expect("read")
        .replace("droop: 0.04", "droop: .inf");
    let p = dir.join("params.yaml");
    std::fs::write(&p, text).expect("write");
    let o = wheel_loader()
        .args([
            "simulate",
            "config/scenarios/turn.yaml",
            "--quiet",
            "--params",
        ])
        .arg(&p)
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("params.yaml:")
            && err.contains("machine.engine.droop")
            && err.contains("finite"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `wheel-loader compare ARGS --out OUT`, and the rows of its compare.json.
fn compare_rows(args: &[&str], out: &std::path::Path) -> Vec<serde_json::Value> {
    let o = wheel_loader()
        .arg("compare")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("compare.json")).expect("json");
    let rows: serde_json::Value = serde_json::from_str(&text).expect("parses");
    rows.as_array().expect("rows").clone()
}

#[test]
fn compare_runs_every_mode_on_the_same_scenario() {
    let out = scratch("compare");
    let rows = compare_rows(
        &[
            "config/scenarios/ramp_10deg.yaml",
            "--modes",
            "open_loop,feedback_ff",
        ],
        &out,
    );
    assert_eq!(rows.len(), 2);
    let dip = |i: usize| rows[i]["max_dip_on_grades_kmh"].as_f64().expect("dip");
    // The same table as the control tests see: feed-forward with feedback beats open loop.
    assert!(dip(1) < dip(0), "dips {} vs {}", dip(1), dip(0));
    assert!(out.join("compare.md").exists() && out.join("compare.svg").exists());
    let _ = std::fs::remove_dir_all(&out);
}

/// `compare` on the loading cycle, every mode with both optimiser
/// strategies: one cycle's row per run, and docs/control.md's table is
/// today's (scripts/figures.sh splices it in with `--update`). The open
/// loop burns the least fuel because it tracks worst (docs/control.md).
#[test]
fn compare_the_loading_cycle_table_in_docs_control_is_todays() {
    let out = scratch("compare-cycle");
    let rows = compare_rows(
        &[
            "config/scenarios/loading_cycle.yaml",
            "--modes",
            "open_loop,feedback,feedback_ff,predictive",
            "--strategies",
            "lowest_rpm,min_fuel",
        ],
        &out,
    );
    assert_eq!(rows.len(), 8, "four modes × two strategies");
    let fuel = |r: &serde_json::Value| r["cycle"]["fuel_g"].as_f64().expect("a cycle's fuel");
    let tracking = |r: &serde_json::Value| -> f64 {
        r["cycle"]["phases"]
            .as_array()
            .expect("phases")
            .iter()
            .map(|p| p["mean_abs_tracking_error_kmh"].as_f64().expect("error"))
            .sum()
    };
    let open: Vec<_> = rows.iter().filter(|r| r["mode"] == "open_loop").collect();
    for r in rows.iter().filter(|r| r["mode"] != "open_loop") {
        for o in &open {
            assert!(
                fuel(o) < fuel(r) && tracking(o) > 2.0 * tracking(r),
                "{o} / {r}"
            );
        }
    }
    let table = std::fs::read_to_string(out.join("cycles.md")).expect("cycles.md");
    let doc = std::fs::read_to_string(root().join("docs/control.md")).expect("readable");
    assert!(
        doc.contains(&table),
        "docs/control.md must contain the loading-cycle table of `wheel-loader compare` (scripts/figures.sh):\n{table}"
    );
    // Only a cycle scenario has a cycle table to splice.
    let o = wheel_loader()
        .args([
            "compare",
            "config/scenarios/flat_steps.yaml",
            "--modes",
            "open_loop",
        ])
        .args(["--update", "docs/control.md", "--out"])
        .arg(out.join("flat"))
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a loading-cycle scenario"));
    let _ = std::fs::remove_dir_all(&out);
}

/// `simulate` draws one loading cycle on its own (`plots/cycle.svg`, the
/// second cycle, its phases named), for cycle scenarios only.
#[test]
fn simulate_draws_one_loading_cycle_for_cycle_scenarios() {
    let out = scratch("cycle-plot");
    for (scn, drawn) in [("loading_cycle", true), ("flat_steps", false)] {
        let st = wheel_loader()
            .args([
                "simulate",
                &format!("config/scenarios/{scn}.yaml"),
                "--quiet",
                "--out",
            ])
            .arg(out.join(scn))
            .status()
            .expect("runs");
        assert!(st.success());
        let svg = std::fs::read_to_string(out.join(scn).join("plots/cycle.svg"));
        assert_eq!(svg.is_ok(), drawn, "{scn}");
        if let Ok(svg) = svg {
            assert!(svg.contains("cycle 2 of 3"));
            for phase in [
                "to_pile",
                "penetrate",
                "reverse_out",
                "to_truck",
                "reverse_back",
            ] {
                assert!(svg.contains(phase), "{phase} not shaded");
            }
            assert!(svg.contains("resistance [kN]"));
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn soak_scenario_writes_the_soak_schedule_and_simulate_traces_and_shades_its_faults() {
    let out = scratch("soak");
    std::fs::create_dir_all(&out).expect("scratch dir");
    let file = out.join("soak.yaml");
    let st = wheel_loader()
        .args([
            "soak-scenario",
            "--seed",
            "7",
            "--duration-s",
            "120",
            "--out",
        ])
        .arg(&file)
        .status()
        .expect("runs");
    assert!(st.success());
    let text = std::fs::read_to_string(&file).expect("written");
    assert_eq!(text, wl_sim::soak::random_scenario(7, 120.0));
    let st = wheel_loader()
        .arg("simulate")
        .arg(&file)
        .args(["--quiet", "--out"])
        .arg(&out)
        .status()
        .expect("runs");
    assert!(st.success());
    let csv = std::fs::read_to_string(out.join("trace.csv")).expect("trace.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).expect(n);
    let (inj, rep) = (col("faults_injected"), col("faults_reported"));
    let (mut injected, mut reported) = (0u32, 0u32);
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        injected |= v[inj].parse::<u32>().expect("injected bits");
        reported |= v[rep].parse::<u32>().expect("reported bits");
    }
    let scn = wl_sim::Scenario::parse(&text, "soak.yaml").expect("parses");
    let kinds = scn
        .faults
        .iter()
        .fold(0u32, |b, w| b | 1 << (w.kind as u32));
    assert_eq!(injected, kinds, "the windows' kinds, as in the scenario");
    assert!(kinds.count_ones() >= 3, "{kinds:b}");
    assert_ne!(reported, 0, "and reported");
    let svg = std::fs::read_to_string(out.join("plots/overview.svg")).expect("overview");
    assert!(svg.contains("fault state_loss"), "fault windows shaded");
    let st = wheel_loader()
        .args(["soak-scenario", "--duration-s", "-1"])
        .output()
        .expect("runs");
    assert_eq!(st.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&out);
}

/// `security generate-artifacts` with the shipped policy makes SROS2's
/// layout: the CA linked as identity and permissions CA, each enclave with
/// its identity (CN = the enclave, UTF8String) and its documents signed
/// (S/MIME, detached, text) by the permissions CA; the permissions grant
/// what the policy says. A second CA's signature does not verify.
#[test]
fn security_keystore_has_sros2s_layout_and_documents_signed_by_its_ca() {
    use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
    use openssl::stack::Stack;
    use openssl::x509::store::X509StoreBuilder;
    use openssl::x509::X509;
    let ks = scratch("keystore");
    let st = wheel_loader()
        .args(["security", "generate-artifacts"])
        .arg(&ks)
        .arg("config/security/policy.xml")
        .env("ROS_DOMAIN_ID", "17")
        .status()
        .expect("runs");
    assert!(st.success());
    let link = |p: &str| std::fs::read_link(ks.join(p)).expect(p);
    assert_eq!(
        link("public/identity_ca.cert.pem"),
        std::path::Path::new("ca.cert.pem")
    );
    assert_eq!(
        link("private/permissions_ca.key.pem"),
        std::path::Path::new("ca.key.pem")
    );
    assert_eq!(
        link("enclaves/operator/permissions_ca.cert.pem"),
        std::path::Path::new("../../public/permissions_ca.cert.pem")
    );
    assert_eq!(
        link("enclaves/operator/governance.p7s"),
        std::path::Path::new("../governance.p7s")
    );
    let ca =
        X509::from_pem(&std::fs::read(ks.join("public/ca.cert.pem")).expect("ca")).expect("pem");
    let mut store = X509StoreBuilder::new().expect("store");
    store.add_cert(ca).expect("add");
    let store = store.build();
    let verify = |p: &str| -> Vec<u8> {
        let text = std::fs::read(ks.join(p)).expect(p);
        assert!(
            String::from_utf8_lossy(&text).contains("Content-Type: text/plain"),
            "{p}: -text"
        );
        let (p7, content) = Pkcs7::from_smime(&text).expect("S/MIME");
        let content = content.expect("detached: the document is in clear");
        let mut out = Vec::new();
        p7.verify(
            &Stack::new().expect("stack"),
            &store,
            Some(&content),
            Some(&mut out),
            Pkcs7Flags::TEXT,
        )
        .unwrap_or_else(|e| panic!("{p}: {e}"));
        out
    };
    let gov = String::from_utf8(verify("enclaves/governance.p7s")).expect("utf-8");
    assert!(gov.contains("<id>17</id>") && gov.contains("<data_protection_kind>ENCRYPT"));
    for enclave in [
        "plant_sim",
        "cruise_controller",
        "operator",
        "recorder",
        "launch",
        "node_container",
    ] {
        let dir = ks.join("enclaves").join(enclave);
        for f in wl_node::security::ENCLAVE_FILES {
            assert!(dir.join(f).is_file(), "{enclave}: {f}");
        }
        let cert =
            X509::from_pem(&std::fs::read(dir.join("cert.pem")).expect("cert")).expect("pem");
        let cn = cert.subject_name().entries().next().expect("CN");
        assert_eq!(cn.data().as_slice(), format!("/{enclave}").as_bytes());
        // UTF8String (tag 12), which RustDDS compares by DER with the permissions.
        let name = format!("/{enclave}");
        let mut utf8 = vec![12u8, name.len() as u8];
        utf8.extend(name.as_bytes());
        let der = cert.subject_name().to_der().expect("der");
        assert!(
            der.windows(utf8.len()).any(|w| w == utf8),
            "{enclave}: CN not UTF8String"
        );
        let key = std::fs::read_to_string(dir.join("key.pem")).expect("key");
        assert!(
            key.starts_with("-----BEGIN PRIVATE KEY-----"),
            "{enclave}: PKCS#8"
        );
        let perms = String::from_utf8(verify(&format!("enclaves/{enclave}/permissions.p7s")))
            .expect("utf-8");
        assert!(perms.contains(&format!("<subject_name>CN=/{enclave}</subject_name>")));
    }
    let op = std::fs::read_to_string(ks.join("enclaves/operator/permissions.xml")).expect("xml");
    let rec = std::fs::read_to_string(ks.join("enclaves/recorder/permissions.xml")).expect("xml");
    let publish = |x: &str| {
        x[x.find("<publish>").expect("publish")..x.find("</publish>").expect("end")].to_string()
    };
    assert!(publish(&op).contains("<topic>rt/cmd_vel</topic>"));
    assert!(!publish(&rec).contains("rt/cmd_vel") && !publish(&rec).contains("/command"));
    // A document signed by another CA does not verify against this one.
    let other = scratch("keystore2");
    assert!(wheel_loader()
        .args(["security", "create-keystore"])
        .arg(&other)
        .status()
        .expect("runs")
        .success());
    let (p7, content) =
        Pkcs7::from_smime(&std::fs::read(other.join("enclaves/governance.p7s")).expect("p7s"))
            .expect("S/MIME");
    assert!(p7
        .verify(
            &Stack::new().expect("stack"),
            &store,
            content.as_deref(),
            None,
            Pkcs7Flags::TEXT
        )
        .is_err());
    // SROS2's refusals: an existing keystore, an enclave outside the policy, a relative name.
    let out = wheel_loader()
        .args(["security", "create-keystore"])
        .arg(&ks)
        .output()
        .expect("runs");
    assert!(
        !out.status.success()
            && String::from_utf8_lossy(&out.stderr).contains("a keystore already")
    );
    let out = wheel_loader()
        .args(["security", "create-permission"])
        .arg(&ks)
        .args(["/nobody", "config/security/policy.xml"])
        .output()
        .expect("runs");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("create-enclave"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = wheel_loader()
        .args(["security", "create-enclave"])
        .arg(&ks)
        .arg("operator")
        .output()
        .expect("runs");
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("not an absolute name"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&ks);
    let _ = std::fs::remove_dir_all(&other);
}
