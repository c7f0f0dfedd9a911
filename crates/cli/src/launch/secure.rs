//! `--secure KEYSTORE`: the enclaves of the node set and its environment.

use super::CONTAINER;
use anyhow::{Context as _, Result};
use std::path::Path;
use wl_msgs::topics::nodes;
use wl_node::security::SecurityEnv;

/// The enclave a node of the set runs in under `--secure`.
pub(super) fn enclave_of(name: &str) -> String {
    if name == CONTAINER {
        wl_node::policy::CONTAINER.into()
    } else {
        format!("/{name}")
    }
}

/// `--secure KEYSTORE`: the launcher's settings and the nodes' environment,
/// once every enclave the launch needs is there (Enforce: a missing one is
/// an error here, not a dead node).
pub(super) fn secure_keystore(
    ks: &Path,
    composed: bool,
) -> Result<(SecurityEnv, Vec<(&'static str, String)>)> {
    let ks = std::path::absolute(ks).with_context(|| format!("bad path {}", ks.display()))?;
    let sec = SecurityEnv::enforce(&ks);
    let mut enclaves: Vec<String> = if composed {
        vec![enclave_of(CONTAINER)]
    } else {
        nodes::ALL.iter().map(|n| enclave_of(n)).collect()
    };
    enclaves.push(wl_node::policy::LAUNCH.into());
    for e in &enclaves {
        sec.plan(Some(e)).with_context(|| {
            format!(
                "launch --secure {}: make the node set's enclaves with `wheel-loader security generate-artifacts {} config/security/policy.xml`",
                ks.display(),
                ks.display()
            )
        })?;
    }
    eprintln!(
        "launch: DDS Security (Enforce) with keystore {}: enclaves {}",
        ks.display(),
        enclaves.join(", ")
    );
    let env = vec![
        ("ROS_SECURITY_ENABLE", "true".to_string()),
        ("ROS_SECURITY_STRATEGY", "Enforce".to_string()),
        ("ROS_SECURITY_KEYSTORE", ks.display().to_string()),
    ];
    Ok((sec, env))
}
