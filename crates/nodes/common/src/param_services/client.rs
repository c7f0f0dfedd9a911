//! A client of another node's parameter services.

use super::service_qos;
use super::value::{from_msg, to_msg};
use anyhow::{anyhow, Result};
use ros2_client::{Name, ServiceMapping, ServiceTypeName};
use wl_msgs::rcl_interfaces::{self as rcl, RosService};
use wl_params::ParamValue;

type Cli<S> = ros2_client::Client<<S as RosService>::Request, <S as RosService>::Response>;

fn client<S: RosService>(
    ros: &mut crate::Ros,
    mapping: ServiceMapping,
    node: &str,
    service: &str,
) -> Result<Cli<S>>
where
    S::Request: Clone + 'static,
    S::Response: 'static,
{
    let full = format!("{}/{service}", node.trim_end_matches('/'));
    let name = Name::parse(&full).map_err(|e| anyhow!("bad service name {full}: {e:?}"))?;
    ros.node_mut()?
        .create_client::<S::Request, S::Response>(
            mapping,
            &name,
            &ServiceTypeName::new(S::PACKAGE, S::NAME),
            service_qos(),
            service_qos(),
        )
        .map_err(|e| anyhow!("cannot call {full}: {e}"))
}

/// A client of another node's parameter services (what `ros2 param` does),
/// for tests and tools.
pub struct ParamClient {
    get: Cli<rcl::GetParameters>,
    set: Cli<rcl::SetParameters>,
    atomic: Cli<rcl::SetParametersAtomically>,
    list: Cli<rcl::ListParameters>,
    describe: Cli<rcl::DescribeParameters>,
}

impl ParamClient {
    /// Clients of the node `node` (fully qualified) with `mapping`; create
    /// before the spinner starts.
    pub fn new(ros: &mut crate::Ros, node: &str, mapping: ServiceMapping) -> Result<Self> {
        Ok(Self {
            get: client::<rcl::GetParameters>(ros, mapping, node, "get_parameters")?,
            set: client::<rcl::SetParameters>(ros, mapping, node, "set_parameters")?,
            atomic: client::<rcl::SetParametersAtomically>(
                ros,
                mapping,
                node,
                "set_parameters_atomically",
            )?,
            list: client::<rcl::ListParameters>(ros, mapping, node, "list_parameters")?,
            describe: client::<rcl::DescribeParameters>(ros, mapping, node, "describe_parameters")?,
        })
    }

    /// Waits until the node answers (a request sent before the services
    /// have matched is lost, so it asks again every 0.5 s), at most `timeout`.
    pub async fn wait(&self, timeout: std::time::Duration) -> Result<()> {
        let deadline = tokio::time::Instant::now() + timeout;
        while tokio::time::Instant::now() < deadline {
            let ask = self.list(&[], 1);
            if let Ok(Ok(_)) =
                tokio::time::timeout(std::time::Duration::from_millis(500), ask).await
            {
                // The other services' endpoints match at about the same time.
                tokio::time::sleep(std::time::Duration::from_millis(300)).await;
                return Ok(());
            }
        }
        Err(anyhow!(
            "the parameter services did not answer within {timeout:?}"
        ))
    }

    /// `get_parameters`.
    pub async fn get(&self, names: &[&str]) -> Result<Vec<Option<ParamValue>>> {
        let names = names.iter().map(|s| s.to_string()).collect();
        let r = self
            .get
            .async_call_service(rcl::GetParametersRequest { names })
            .await
            .map_err(|e| anyhow!("get_parameters: {e:?}"))?;
        Ok(r.values.iter().map(from_msg).collect())
    }

    /// `set_parameters`.
    pub async fn set(
        &self,
        params: &[(&str, ParamValue)],
    ) -> Result<Vec<rcl::SetParametersResult>> {
        let parameters = Self::params(params);
        let r = self
            .set
            .async_call_service(rcl::SetParametersRequest { parameters })
            .await
            .map_err(|e| anyhow!("set_parameters: {e:?}"))?;
        Ok(r.results)
    }

    /// `set_parameters_atomically`.
    pub async fn set_atomically(
        &self,
        params: &[(&str, ParamValue)],
    ) -> Result<rcl::SetParametersResult> {
        let parameters = Self::params(params);
        let r = self
            .atomic
            .async_call_service(rcl::SetParametersAtomicallyRequest { parameters })
            .await
            .map_err(|e| anyhow!("set_parameters_atomically: {e:?}"))?;
        Ok(r.result)
    }

    /// `list_parameters`.
    pub async fn list(&self, prefixes: &[&str], depth: u64) -> Result<rcl::ListParametersResult> {
        let prefixes = prefixes.iter().map(|s| s.to_string()).collect();
        let r = self
            .list
            .async_call_service(rcl::ListParametersRequest { prefixes, depth })
            .await
            .map_err(|e| anyhow!("list_parameters: {e:?}"))?;
        Ok(r.result)
    }

    /// `describe_parameters`.
    pub async fn describe(&self, names: &[&str]) -> Result<Vec<rcl::ParameterDescriptor>> {
        let names = names.iter().map(|s| s.to_string()).collect();
        let r = self
            .describe
            .async_call_service(rcl::DescribeParametersRequest { names })
            .await
            .map_err(|e| anyhow!("describe_parameters: {e:?}"))?;
        Ok(r.descriptors)
    }

    fn params(params: &[(&str, ParamValue)]) -> Vec<rcl::Parameter> {
        params
            .iter()
            .map(|(n, v)| rcl::Parameter {
                name: n.to_string(),
                value: to_msg(v),
            })
            .collect()
    }
}
