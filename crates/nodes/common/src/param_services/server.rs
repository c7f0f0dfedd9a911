//! The six parameter services and `/parameter_events` of a node on DDS,
//! served on a thread of their own apart from the node's control loop.

use super::gate::{Gated, RequestGate, REQUESTS_PER_S};
use super::service_qos;
use super::store::{ParamStore, SetOutcome};
use anyhow::{anyhow, Result};
use ros2_client::{Name, Publisher, Server, ServiceMapping, ServiceTypeName};
use wl_msgs::rcl_interfaces::{self as rcl, RosService};
use wl_params::MachineConfig;

type Srv<S> = Server<<S as RosService>::Request, <S as RosService>::Response>;

/// The six parameter services and `/parameter_events` of a node.
pub struct ParamServer {
    store: ParamStore,
    node: String,
    get: Srv<rcl::GetParameters>,
    types: Srv<rcl::GetParameterTypes>,
    set: Srv<rcl::SetParameters>,
    atomic: Srv<rcl::SetParametersAtomically>,
    list: Srv<rcl::ListParameters>,
    describe: Srv<rcl::DescribeParameters>,
    events: Publisher<rcl::ParameterEvent>,
    gate: RequestGate,
    clock: crate::clock::Monotonic,
    warn: wl_node_core::Throttle,
}

/// One request, taken from whichever service had one.
pub enum Request {
    /// `get_parameters`.
    Get(ros2_client::RmwRequestId, rcl::GetParametersRequest),
    /// `get_parameter_types`.
    Types(ros2_client::RmwRequestId, rcl::GetParameterTypesRequest),
    /// `set_parameters`.
    Set(ros2_client::RmwRequestId, rcl::SetParametersRequest),
    /// `set_parameters_atomically`.
    Atomic(
        ros2_client::RmwRequestId,
        rcl::SetParametersAtomicallyRequest,
    ),
    /// `list_parameters`.
    List(ros2_client::RmwRequestId, rcl::ListParametersRequest),
    /// `describe_parameters`.
    Describe(ros2_client::RmwRequestId, rcl::DescribeParametersRequest),
}

fn server<S: RosService>(
    ros: &mut crate::Ros,
    mapping: ServiceMapping,
    service: &str,
) -> Result<Srv<S>>
where
    S::Request: Clone + 'static,
    S::Response: 'static,
{
    let full = format!("{}/{service}", ros.fq_name().trim_end_matches('/'));
    let name = Name::parse(&full).map_err(|e| anyhow!("bad service name {full}: {e:?}"))?;
    ros.node_mut()?
        .create_server::<S::Request, S::Response>(
            mapping,
            &name,
            &ServiceTypeName::new(S::PACKAGE, S::NAME),
            service_qos(),
            service_qos(),
        )
        .map_err(|e| anyhow!("cannot serve {full}: {e}"))
}

impl ParamServer {
    /// Serves `store` on `ros`'s node (before its spinner starts), with the
    /// node's `parameter_service_mapping`.
    pub fn new(ros: &mut crate::Ros, store: ParamStore) -> Result<Self> {
        let mapping = match store.config.ros[store.index].service_mapping {
            wl_params::ServiceMapping::Cyclone => ServiceMapping::Cyclone,
            wl_params::ServiceMapping::Enhanced => ServiceMapping::Enhanced,
        };
        let events = ros.publisher::<rcl::ParameterEvent>(&wl_msgs::topics::PARAMETER_EVENTS)?;
        Ok(Self {
            node: ros.fq_name().to_string(),
            get: server::<rcl::GetParameters>(ros, mapping, "get_parameters")?,
            types: server::<rcl::GetParameterTypes>(ros, mapping, "get_parameter_types")?,
            set: server::<rcl::SetParameters>(ros, mapping, "set_parameters")?,
            atomic: server::<rcl::SetParametersAtomically>(
                ros,
                mapping,
                "set_parameters_atomically",
            )?,
            list: server::<rcl::ListParameters>(ros, mapping, "list_parameters")?,
            describe: server::<rcl::DescribeParameters>(ros, mapping, "describe_parameters")?,
            events,
            store,
            gate: RequestGate::default(),
            clock: crate::clock::Monotonic::start(),
            warn: wl_node_core::Throttle::per_second(),
        })
    }

    /// A WARN, at most one a second (with the count held back).
    fn warn(&mut self, text: &str) {
        if let Some(line) = self.warn.admit(self.clock.now(), text) {
            log::warn!("{line}");
        }
    }

    /// The parameters.
    pub fn store(&self) -> &ParamStore {
        &self.store
    }

    /// Announces every parameter on `/parameter_events` (as rclcpp does on declaring).
    pub async fn announce(&self, stamp: wl_msgs::builtin_interfaces::Time) {
        let e = rcl::ParameterEvent {
            stamp,
            node: self.node.clone(),
            new_parameters: self.store.all(),
            ..rcl::ParameterEvent::default()
        };
        crate::publish(&self.events, e, &wl_msgs::topics::PARAMETER_EVENTS).await;
    }

    /// The next request to any of the six services that the gate lets
    /// through (one too large is refused here, one over the rate dropped).
    pub async fn next(&mut self) -> Request {
        loop {
            let req = self.receive().await;
            let (names, bytes) = req.size();
            match self.gate.admit(self.clock.now(), names, bytes) {
                Ok(()) => return req,
                Err(Gated::RateLimited) => {
                    let text = format!(
                        "parameter requests over {REQUESTS_PER_S}/s: dropped ({} so far)",
                        self.gate.dropped()
                    );
                    self.warn(&text);
                }
                Err(Gated::TooLarge(why)) => {
                    self.warn(&why);
                    self.refuse(req, why).await;
                }
            }
        }
    }

    /// Answers `req` with nothing but the refusal `why`.
    async fn refuse(&self, req: Request, why: String) {
        let fail = || rcl::SetParametersResult {
            successful: false,
            reason: why.clone(),
        };
        let r = match req {
            Request::Get(id, _) => self.get.async_send_response(id, Default::default()).await,
            Request::Types(id, _) => self.types.async_send_response(id, Default::default()).await,
            Request::List(id, _) => self.list.async_send_response(id, Default::default()).await,
            Request::Describe(id, _) => {
                self.describe
                    .async_send_response(id, Default::default())
                    .await
            }
            Request::Set(id, _) => {
                let results = vec![fail()];
                self.set
                    .async_send_response(id, rcl::SetParametersResponse { results })
                    .await
            }
            Request::Atomic(id, _) => {
                let result = fail();
                self.atomic
                    .async_send_response(id, rcl::SetParametersAtomicallyResponse { result })
                    .await
            }
        };
        if let Err(e) = r {
            log::debug!("cannot answer a refused parameter request: {e}");
        }
    }

    /// The next request to any of the six services, as it came.
    async fn receive(&mut self) -> Request {
        loop {
            let r = tokio::select! {
                r = self.get.async_receive_request() => r.map(|(i, q)| Request::Get(i, q)),
                r = self.types.async_receive_request() => r.map(|(i, q)| Request::Types(i, q)),
                r = self.set.async_receive_request() => r.map(|(i, q)| Request::Set(i, q)),
                r = self.atomic.async_receive_request() => r.map(|(i, q)| Request::Atomic(i, q)),
                r = self.list.async_receive_request() => r.map(|(i, q)| Request::List(i, q)),
                r = self.describe.async_receive_request() => r.map(|(i, q)| Request::Describe(i, q)),
            };
            match r {
                Ok(req) => return req,
                Err(e) => self.warn(&format!("bad parameter service request: {e}")),
            }
        }
    }

    /// Answers `req`; when a set changed the configuration, `on_change`
    /// gets it before the answer goes out, and it is returned.
    pub async fn handle(
        &mut self,
        req: Request,
        stamp: wl_msgs::builtin_interfaces::Time,
        on_change: impl FnOnce(&MachineConfig),
    ) -> Option<MachineConfig> {
        // The node takes a change before the client learns of it, so a
        // state the client sends after the answer meets the new values.
        let mut on_change = Some(on_change);
        let mut took = |o: &SetOutcome, config: &MachineConfig| {
            if !o.changed.is_empty() {
                if let Some(f) = on_change.take() {
                    f(config);
                }
            }
        };
        let sent = |r: Result<(), ros2_client::WriteError<()>>| {
            if let Err(e) = r {
                crate::logging::warn_limited(
                    "parameter answers",
                    &format!("cannot answer a parameter request: {e}"),
                );
            }
        };
        let outcome = match req {
            Request::Get(id, q) => {
                let values = self.store.get_parameters(&q.names);
                sent(
                    self.get
                        .async_send_response(id, rcl::GetParametersResponse { values })
                        .await,
                );
                None
            }
            Request::Types(id, q) => {
                let types = self.store.get_types(&q.names);
                sent(
                    self.types
                        .async_send_response(id, rcl::GetParameterTypesResponse { types })
                        .await,
                );
                None
            }
            Request::List(id, q) => {
                let result = self.store.list(&q.prefixes, q.depth);
                sent(
                    self.list
                        .async_send_response(id, rcl::ListParametersResponse { result })
                        .await,
                );
                None
            }
            Request::Describe(id, q) => {
                let descriptors = self.store.describe(&q.names);
                sent(
                    self.describe
                        .async_send_response(id, rcl::DescribeParametersResponse { descriptors })
                        .await,
                );
                None
            }
            Request::Set(id, q) => {
                let o = self.store.set(&q.parameters);
                took(&o, &self.store.config);
                sent(
                    self.set
                        .async_send_response(
                            id,
                            rcl::SetParametersResponse {
                                results: o.results.clone(),
                            },
                        )
                        .await,
                );
                Some(o)
            }
            Request::Atomic(id, q) => {
                let o = self.store.set_atomically(&q.parameters);
                took(&o, &self.store.config);
                let result = o.results.first().cloned().unwrap_or_default();
                sent(
                    self.atomic
                        .async_send_response(id, rcl::SetParametersAtomicallyResponse { result })
                        .await,
                );
                Some(o)
            }
        }?;
        for r in outcome.results.iter().filter(|r| !r.successful) {
            self.warn(&format!("parameter set refused: {}", r.reason));
        }
        if outcome.changed.is_empty() {
            return None;
        }
        let names: Vec<&str> = outcome.changed.iter().map(|p| p.name.as_str()).collect();
        log::info!("parameters set: {}", names.join(", "));
        let e = rcl::ParameterEvent {
            stamp,
            node: self.node.clone(),
            changed_parameters: outcome.changed,
            ..rcl::ParameterEvent::default()
        };
        crate::publish(&self.events, e, &wl_msgs::topics::PARAMETER_EVENTS).await;
        Some(self.store.config.clone())
    }

    /// Drops the servers and the publisher (before the node goes).
    pub fn close(self) {}

    /// Serves the requests on a thread of their own, apart from the node's
    /// control loop: a request's work (a set validates the whole
    /// configuration once per parameter, milliseconds for a large one)
    /// never delays a command. What a set changed comes back through the
    /// handle; the handle's stamp is the one change events carry.
    pub fn spawn(mut self) -> Result<ParamHandle> {
        let (tx, changes) = tokio::sync::mpsc::unbounded_channel();
        let (stop_tx, mut stop) = tokio::sync::oneshot::channel::<()>();
        let stamp = std::sync::Arc::new(std::sync::atomic::AtomicU64::new(0f64.to_bits()));
        let shared = stamp.clone();
        let name = format!("params {}", self.node);
        let thread = std::thread::Builder::new().name(name).spawn(move || {
            let rt = match tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            {
                Ok(rt) => rt,
                Err(e) => {
                    log::error!("parameter services: cannot start their runtime: {e}");
                    return;
                }
            };
            rt.block_on(async move {
                loop {
                    tokio::select! {
                        _ = &mut stop => break,
                        req = self.next() => {
                            let t = f64::from_bits(shared.load(std::sync::atomic::Ordering::Relaxed));
                            let stamp = crate::convert::stamp(t);
                            let send = |c: &MachineConfig| {
                                // The node is going when nobody listens.
                                let _ = tx.send(c.clone());
                            };
                            self.handle(req, stamp, send).await;
                        }
                    }
                }
                self.close();
            });
        })?;
        Ok(ParamHandle {
            changes,
            stamp,
            stop: Some(stop_tx),
            thread: Some(thread),
        })
    }
}

/// The node's side of its parameter services running apart
/// ([`ParamServer::spawn`]).
pub struct ParamHandle {
    changes: tokio::sync::mpsc::UnboundedReceiver<MachineConfig>,
    stamp: std::sync::Arc<std::sync::atomic::AtomicU64>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl ParamHandle {
    /// The configuration after the next set that changed it (never, once
    /// the services stopped).
    pub async fn next(&mut self) -> MachineConfig {
        match self.changes.recv().await {
            Some(c) => c,
            None => std::future::pending().await,
        }
    }

    /// The stamp (s) of the node's time that change events carry from now on.
    pub fn set_stamp(&self, t_s: f64) {
        self.stamp
            .store(t_s.to_bits(), std::sync::atomic::Ordering::Relaxed);
    }

    /// Stops the services and drops them (before the node goes).
    pub fn close(mut self) {
        self.stop_and_join();
    }

    fn stop_and_join(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            if t.join().is_err() {
                log::error!("the parameter services' thread panicked");
            }
        }
    }
}

impl Drop for ParamHandle {
    fn drop(&mut self) {
        self.stop_and_join();
    }
}
