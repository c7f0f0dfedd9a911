//! The DDS participant: secured as the security plan says (or falling
//! back, unsecured, when the strategy permits), within the discovery range.

use crate::security::{Plan, SecurityError, Strategy};
use anyhow::{anyhow, Result};
use ros2_client::Context;

/// The participant `plan` asks for, within `discovery`'s range; Permissive
/// falls back to an unsecured one (WARN) when the files are missing or DDS
/// refuses them. Built here rather than by `Context::with_options`, which
/// has no discovery settings.
pub(super) fn context(
    domain: u16,
    plan: &Plan,
    who: &str,
    discovery: &crate::discovery::Discovery,
    peers: &[std::net::Ipv4Addr],
) -> Result<Context> {
    use ros2_client::dds::rustdds::{
        DomainParticipantBuilder, DomainParticipantSecurityConfigFiles,
    };
    let build = |dpb: DomainParticipantBuilder| {
        let dp = discovery
            .apply(dpb, peers)
            .build()
            .map_err(|e| e.to_string())?;
        Context::from_domain_participant(dp).map_err(|e| e.to_string())
    };
    let plain = || {
        build(DomainParticipantBuilder::new(domain))
            .map_err(|e| anyhow!("cannot open a DDS participant on domain {domain}: {e}"))
    };
    let unsecured = |why: &SecurityError| {
        log::warn!(
            "{who}: ROS_SECURITY_ENABLE=true, ROS_SECURITY_STRATEGY not Enforce: running UNSECURED, as \
             rcl's Permissive strategy does: {why}"
        );
        plain()
    };
    match plan {
        Plan::Off => plain(),
        Plan::Fallback(why) => unsecured(why),
        Plan::Secured {
            enclave,
            dir,
            strategy,
        } => {
            let files =
                DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new());
            match build(DomainParticipantBuilder::new(domain).builtin_security(files)) {
                Ok(c) => {
                    log::info!(
                        "{who}: DDS Security on ({strategy:?}): enclave {enclave} ({})",
                        dir.display()
                    );
                    Ok(c)
                }
                Err(e) => {
                    let why = SecurityError::Refused {
                        enclave: enclave.clone(),
                        dir: dir.clone(),
                        reason: e.to_string(),
                    };
                    match strategy {
                        Strategy::Enforce => Err(why.into()),
                        Strategy::Permissive => unsecured(&why),
                    }
                }
            }
        }
    }
}
