//! A node's parameters at run time, served as `ros2 param` expects.
//!
//! ros2-client serves parameter services only with the Enhanced service
//! mapping and without descriptors or whole-set validation (docs/dev/ros2-client-notes.md, "Parameters"), so
//! the nodes turn its services off and serve the six `rcl_interfaces`
//! services here, by default with the mapping rmw_cyclonedds_cpp uses
//! (`parameter_service_mapping`).
//!
//! - Every key the node reads from its parameter file(s) is declared, with
//!   the type and range the loader checks ([`wl_params::Spec`]) and the
//!   comment that documents it in the file as description.
//! - A set is validated exactly as at start-up (type, range, rules across
//!   keys such as contiguous gain bands: [`MachineConfig::with_node`]).
//!   `set_parameters_atomically` applies all or none; `set_parameters`
//!   follows rclcpp, one result per parameter, each applied on top of the
//!   ones before it only if the whole configuration stays valid. A refused
//!   set keeps the old values and says why.
//! - Keys the node cannot change while running are read-only: the machine
//!   (`machine.*`), timing (`period_s`, `step_s`, `model`), the
//!   reference shaper the optimiser and the controller share, and the
//!   ROS-level keys (`use_sim_time`, `lockstep`, the mapping).
//! - Each change is published on `/parameter_events`.
//!
//! [`ParamStore`] is the logic (no DDS, unit-tested); [`ParamServer`] puts
//! it on DDS.

use anyhow::{anyhow, Result};
use ros2_client::{Name, Publisher, Server, ServiceMapping, ServiceTypeName};
use std::collections::BTreeMap;
use wl_msgs::rcl_interfaces::{self as rcl, parameter_type as pt, RosService};
use wl_params::{Entry, MachineConfig, Origin, ParamFile, ParamValue, Range, Spec};

/// Keys no node may change while running (prefixes end in `.`).
const READ_ONLY: [&str; 13] = [
    "machine.",
    "foreign_publishers",
    "stamp_ahead_s",
    "stamp_back_s",
    "period_s",
    "step_s",
    "model",
    "use_sim_time",
    "lockstep",
    "lockstep_operator",
    "parameter_service_mapping",
    "reference_",
    "seed",
];

/// Why each read-only key is.
fn read_only_reason(name: &str) -> &'static str {
    if name.starts_with("machine.") || name == "model" {
        "the machine is fixed while running (restart with -p)"
    } else if name == "foreign_publishers" {
        "who may drive the node is fixed while running: a set could not refuse the sender itself (restart with -p)"
    } else if name.starts_with("reference_") {
        "the optimiser and the controller shape the same reference from it (restart with -p)"
    } else {
        "set at start-up (restart with -p)"
    }
}

fn is_read_only(name: &str) -> bool {
    READ_ONLY.iter().any(|p| {
        if p.ends_with('.') || p.ends_with('_') {
            name.starts_with(p)
        } else {
            name == *p
        }
    })
}

/// A ROS parameter value from ours.
pub fn to_msg(v: &ParamValue) -> rcl::ParameterValue {
    let mut m = rcl::ParameterValue::default();
    match v {
        ParamValue::Bool(b) => (m.type_, m.bool_value) = (pt::BOOL, *b),
        ParamValue::Integer(i) => (m.type_, m.integer_value) = (pt::INTEGER, *i),
        ParamValue::Double(d) => (m.type_, m.double_value) = (pt::DOUBLE, *d),
        ParamValue::String(s) => (m.type_, m.string_value) = (pt::STRING, s.clone()),
        ParamValue::BoolArray(a) => (m.type_, m.bool_array_value) = (pt::BOOL_ARRAY, a.clone()),
        ParamValue::IntegerArray(a) => {
            (m.type_, m.integer_array_value) = (pt::INTEGER_ARRAY, a.clone())
        }
        ParamValue::DoubleArray(a) => {
            (m.type_, m.double_array_value) = (pt::DOUBLE_ARRAY, a.clone())
        }
        ParamValue::StringArray(a) => {
            (m.type_, m.string_array_value) = (pt::STRING_ARRAY, a.clone())
        }
    }
    m
}

/// Ours from a ROS parameter value (`None`: not set, or a byte array,
/// which no key of the project holds).
pub fn from_msg(m: &rcl::ParameterValue) -> Option<ParamValue> {
    Some(match m.type_ {
        pt::BOOL => ParamValue::Bool(m.bool_value),
        pt::INTEGER => ParamValue::Integer(m.integer_value),
        pt::DOUBLE => ParamValue::Double(m.double_value),
        pt::STRING => ParamValue::String(m.string_value.clone()),
        pt::BOOL_ARRAY => ParamValue::BoolArray(m.bool_array_value.clone()),
        pt::INTEGER_ARRAY => ParamValue::IntegerArray(m.integer_array_value.clone()),
        pt::DOUBLE_ARRAY => ParamValue::DoubleArray(m.double_array_value.clone()),
        pt::STRING_ARRAY => ParamValue::StringArray(m.string_array_value.clone()),
        _ => return None,
    })
}

fn type_code(v: &ParamValue) -> u8 {
    to_msg(v).type_
}

fn type_label(code: u8) -> &'static str {
    match code {
        pt::BOOL => "bool",
        pt::INTEGER => "integer",
        pt::DOUBLE => "double",
        pt::STRING => "string",
        pt::BYTE_ARRAY => "byte_array",
        pt::BOOL_ARRAY => "bool_array",
        pt::INTEGER_ARRAY => "integer_array",
        pt::DOUBLE_ARRAY => "double_array",
        pt::STRING_ARRAY => "string_array",
        _ => "not set",
    }
}

/// The value in the type its spec asks for (a YAML `1` for a double key is `1.0`).
fn normalised(v: &ParamValue, spec: Option<&Spec>) -> ParamValue {
    match (spec, v) {
        (Some(Spec::Double(_)), ParamValue::Integer(i)) => ParamValue::Double(*i as f64),
        (Some(Spec::DoubleArray { .. }), ParamValue::IntegerArray(a)) => {
            ParamValue::DoubleArray(a.iter().map(|&i| i as f64).collect())
        }
        _ => v.clone(),
    }
}

fn range_text(r: &Range) -> String {
    format!("in {r}")
}

fn float_range(r: &Range) -> Vec<rcl::FloatingPointRange> {
    if r.lo.is_finite() && r.hi.is_finite() {
        vec![rcl::FloatingPointRange {
            from_value: r.lo,
            to_value: r.hi,
            step: 0.0,
        }]
    } else {
        Vec::new()
    }
}

/// A node's declared parameters, their descriptors and the validated
/// configuration they make.
#[derive(Debug, Clone)]
pub struct ParamStore {
    index: usize,
    entries: BTreeMap<String, Entry>,
    descriptors: BTreeMap<String, rcl::ParameterDescriptor>,
    config: MachineConfig,
}

/// What a set did.
#[derive(Debug, Clone, PartialEq)]
pub struct SetOutcome {
    /// One result per requested parameter (atomic: one for all).
    pub results: Vec<rcl::SetParametersResult>,
    /// The parameters that changed, with their new values.
    pub changed: Vec<rcl::Parameter>,
}

impl ParamStore {
    /// The parameters of node `index` (`wl_params::NODE_NAMES` order) as
    /// loaded, described from the comments of `files`.
    pub fn new(
        index: usize,
        params: &wl_params::NodeParams,
        config: &MachineConfig,
        files: &[ParamFile],
    ) -> Self {
        let mut entries = BTreeMap::new();
        let mut descriptors = BTreeMap::new();
        for (name, e) in &params.entries {
            let spec = params.specs.get(name);
            let value = normalised(&e.value, spec);
            let description = e
                .origin
                .line
                .and_then(|l| {
                    files
                        .iter()
                        .rev()
                        .find(|f| f.path == e.origin.file)
                        .and_then(|f| f.comment_for(l))
                })
                .unwrap_or_default();
            let mut d = rcl::ParameterDescriptor {
                name: name.clone(),
                type_: type_code(&value),
                description,
                read_only: is_read_only(name),
                ..rcl::ParameterDescriptor::default()
            };
            let mut constraints = Vec::new();
            match spec {
                Some(Spec::Double(r)) => {
                    d.floating_point_range = float_range(r);
                    constraints.push(range_text(r));
                }
                Some(Spec::DoubleArray { range, len }) => {
                    constraints.push(format!("every element {}", range_text(range)));
                    if let Some(n) = len {
                        constraints.push(format!("{n} elements"));
                    }
                }
                Some(Spec::Integer { lo, hi }) => {
                    d.integer_range = vec![rcl::IntegerRange {
                        from_value: *lo,
                        to_value: *hi,
                        step: 1,
                    }];
                    constraints.push(format!("in [{lo}, {hi}]"));
                }
                Some(Spec::Choice(options)) => {
                    constraints.push(format!("one of {}", options.join(", ")));
                }
                Some(Spec::Bool | Spec::String) | None => {}
            }
            if name.starts_with("regions.") && name.contains("motor_speed_") {
                constraints.push(
                    "bands low, intermediate, high contiguous from 0 (each max = the next min)"
                        .into(),
                );
            }
            if d.read_only {
                constraints.push(format!("read-only: {}", read_only_reason(name)));
            }
            d.additional_constraints = constraints.join("; ");
            descriptors.insert(name.clone(), d);
            entries.insert(
                name.clone(),
                Entry {
                    value,
                    origin: e.origin.clone(),
                },
            );
        }
        Self {
            index,
            entries,
            descriptors,
            config: config.clone(),
        }
    }

    /// The configuration the current values make.
    pub fn config(&self) -> &MachineConfig {
        &self.config
    }

    /// The current value of `name`.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.entries.get(name).map(|e| &e.value)
    }

    /// Every parameter, as `/parameter_events` announces a new node.
    pub fn all(&self) -> Vec<rcl::Parameter> {
        self.entries
            .iter()
            .map(|(n, e)| rcl::Parameter {
                name: n.clone(),
                value: to_msg(&e.value),
            })
            .collect()
    }

    /// `get_parameters`: unknown names give a NOT_SET value, as rclcpp does.
    pub fn get_parameters(&self, names: &[String]) -> Vec<rcl::ParameterValue> {
        names
            .iter()
            .map(|n| self.get(n).map(to_msg).unwrap_or_default())
            .collect()
    }

    /// `get_parameter_types`.
    pub fn get_types(&self, names: &[String]) -> Vec<u8> {
        names
            .iter()
            .map(|n| self.get(n).map_or(pt::NOT_SET, type_code))
            .collect()
    }

    /// `describe_parameters`: unknown names are described as not set.
    pub fn describe(&self, names: &[String]) -> Vec<rcl::ParameterDescriptor> {
        names
            .iter()
            .map(|n| {
                self.descriptors
                    .get(n)
                    .cloned()
                    .unwrap_or_else(|| rcl::ParameterDescriptor {
                        name: n.clone(),
                        ..rcl::ParameterDescriptor::default()
                    })
            })
            .collect()
    }

    /// `list_parameters`, with rclcpp's prefix and depth rules (depth 0 =
    /// any; a name's depth is its number of `.`-separated levels below the prefix).
    pub fn list(&self, prefixes: &[String], depth: u64) -> rcl::ListParametersResult {
        let mut names = Vec::new();
        let mut found_prefixes: Vec<String> = Vec::new();
        for name in self.entries.keys() {
            let levels = |rest: &str| rest.matches('.').count() as u64 + 1;
            let ok = if prefixes.is_empty() {
                depth == rcl::DEPTH_RECURSIVE || levels(name) <= depth
            } else {
                prefixes.iter().any(|p| {
                    name == p
                        || name.strip_prefix(&format!("{p}.")).is_some_and(|rest| {
                            depth == rcl::DEPTH_RECURSIVE || levels(rest) <= depth
                        })
                })
            };
            if ok {
                names.push(name.clone());
                if let Some((pre, _)) = name.rsplit_once('.') {
                    if !found_prefixes.iter().any(|p| p == pre) {
                        found_prefixes.push(pre.to_string());
                    }
                }
            }
        }
        rcl::ListParametersResult {
            names,
            prefixes: found_prefixes,
        }
    }

    /// The checks of one parameter on its own: declared, writable, same type.
    fn check_one(&self, p: &rcl::Parameter) -> Result<ParamValue, String> {
        let Some(d) = self.descriptors.get(&p.name) else {
            return Err(format!("parameter '{}' is not declared", p.name));
        };
        if d.read_only {
            return Err(format!(
                "parameter '{}' is read-only: {}",
                p.name,
                read_only_reason(&p.name)
            ));
        }
        let Some(v) = from_msg(&p.value) else {
            return Err(format!(
                "parameter '{}' cannot be set to {} (undeclaring is not allowed)",
                p.name,
                type_label(p.value.type_)
            ));
        };
        if type_code(&v) != d.type_ {
            return Err(format!(
                "wrong parameter type: '{}' is {}, setting it to {} is not allowed",
                p.name,
                type_label(d.type_),
                type_label(p.value.type_)
            ));
        }
        Ok(v)
    }

    /// The configuration with `changes` applied, checked as a whole.
    fn try_apply(
        &self,
        entries: &BTreeMap<String, Entry>,
        changes: &[(String, ParamValue)],
    ) -> Result<(BTreeMap<String, Entry>, MachineConfig), String> {
        let mut next = entries.clone();
        for (name, v) in changes {
            next.insert(
                name.clone(),
                Entry {
                    value: v.clone(),
                    origin: Origin {
                        file: "<set_parameters>".into(),
                        line: None,
                    },
                },
            );
        }
        let config = self
            .config
            .with_node(self.index, &next, "<set_parameters>")
            .map_err(|e| e.to_string())?;
        Ok((next, config))
    }

    fn commit(&mut self, entries: BTreeMap<String, Entry>, config: MachineConfig) {
        self.entries = entries;
        self.config = config;
    }

    fn changed(changes: &[(String, ParamValue)]) -> Vec<rcl::Parameter> {
        changes
            .iter()
            .map(|(n, v)| rcl::Parameter {
                name: n.clone(),
                value: to_msg(v),
            })
            .collect()
    }

    /// `set_parameters_atomically`: every parameter checked, then the whole
    /// configuration; all applied or none.
    pub fn set_atomically(&mut self, params: &[rcl::Parameter]) -> SetOutcome {
        let fail = |reason: String| SetOutcome {
            results: vec![rcl::SetParametersResult {
                successful: false,
                reason,
            }],
            changed: Vec::new(),
        };
        let mut changes = Vec::new();
        for p in params {
            match self.check_one(p) {
                Ok(v) => changes.push((p.name.clone(), v)),
                Err(why) => return fail(why),
            }
        }
        match self.try_apply(&self.entries, &changes) {
            Ok((entries, config)) => {
                self.commit(entries, config);
                SetOutcome {
                    results: vec![rcl::SetParametersResult {
                        successful: true,
                        reason: String::new(),
                    }],
                    changed: Self::changed(&changes),
                }
            }
            Err(why) => fail(why),
        }
    }

    /// `set_parameters`: one result per parameter, in order, each applied
    /// on top of the ones before it if the configuration stays valid
    /// (rclcpp's semantics; never an inconsistent configuration).
    pub fn set(&mut self, params: &[rcl::Parameter]) -> SetOutcome {
        let mut results = Vec::new();
        let mut applied = Vec::new();
        for p in params {
            let r = self.check_one(p).and_then(|v| {
                let change = [(p.name.clone(), v)];
                let (entries, config) = self.try_apply(&self.entries, &change)?;
                self.commit(entries, config);
                applied.extend(change);
                Ok(())
            });
            results.push(rcl::SetParametersResult {
                successful: r.is_ok(),
                reason: r.err().unwrap_or_default(),
            });
        }
        SetOutcome {
            results,
            changed: Self::changed(&applied),
        }
    }
}

/// At most this many names (or parameters) in one request: a node has
/// under 100 parameters, and `ros2 param load` sends them in one set.
pub const MAX_NAMES_PER_REQUEST: usize = 256;

/// At most this many bytes of names and values in one request.
pub const MAX_REQUEST_BYTES: usize = 64 * 1024;

/// Requests a second the services answer, on average ...
pub const REQUESTS_PER_S: f64 = 20.0;

/// ... and in a burst (`ros2 param dump` of every node is a few dozen).
pub const REQUEST_BURST: f64 = 40.0;

/// What the gate of the parameter services lets through: the work one
/// request can cost the node's loop is bounded in size, and the requests
/// in rate (a token bucket), so a flood of them cannot starve control.
#[derive(Debug, Clone)]
pub struct RequestGate {
    tokens: f64,
    last: Option<std::time::Duration>,
    dropped: u64,
}

/// Why a request is not served.
#[derive(Debug, Clone, PartialEq)]
pub enum Gated {
    /// Over the rate: dropped unanswered (answering costs too).
    RateLimited,
    /// Too large: answered with this refusal.
    TooLarge(String),
}

impl Default for RequestGate {
    fn default() -> Self {
        Self {
            tokens: REQUEST_BURST,
            last: None,
            dropped: 0,
        }
    }
}

impl RequestGate {
    /// Whether a request of `names` names and `bytes` bytes, received at
    /// `now` (the node's monotonic time), is served.
    pub fn admit(
        &mut self,
        now: std::time::Duration,
        names: usize,
        bytes: usize,
    ) -> Result<(), Gated> {
        if let Some(l) = self.last {
            let dt = now.saturating_sub(l).as_secs_f64();
            self.tokens = (self.tokens + dt * REQUESTS_PER_S).min(REQUEST_BURST);
        }
        self.last = Some(now);
        if self.tokens < 1.0 {
            self.dropped += 1;
            return Err(Gated::RateLimited);
        }
        self.tokens -= 1.0;
        if names > MAX_NAMES_PER_REQUEST || bytes > MAX_REQUEST_BYTES {
            return Err(Gated::TooLarge(format!(
                "request refused: {names} names, {bytes} bytes; at most {MAX_NAMES_PER_REQUEST} names and {MAX_REQUEST_BYTES} bytes per request"
            )));
        }
        Ok(())
    }

    /// Requests dropped over the rate so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

fn value_bytes(v: &rcl::ParameterValue) -> usize {
    v.string_value.len()
        + v.byte_array_value.len()
        + v.bool_array_value.len()
        + 8 * (v.integer_array_value.len() + v.double_array_value.len())
        + v.string_array_value.iter().map(String::len).sum::<usize>()
        + 8 * v.string_array_value.len()
}

fn names_bytes(names: &[String]) -> (usize, usize) {
    (names.len(), names.iter().map(|n| n.len() + 4).sum())
}

fn params_bytes(ps: &[rcl::Parameter]) -> (usize, usize) {
    (
        ps.len(),
        ps.iter()
            .map(|p| p.name.len() + 4 + 16 + value_bytes(&p.value))
            .sum(),
    )
}

impl Request {
    /// How many names and bytes it carries.
    fn size(&self) -> (usize, usize) {
        match self {
            Self::Get(_, q) => names_bytes(&q.names),
            Self::Types(_, q) => names_bytes(&q.names),
            Self::Describe(_, q) => names_bytes(&q.names),
            Self::List(_, q) => names_bytes(&q.prefixes),
            Self::Set(_, q) => params_bytes(&q.parameters),
            Self::Atomic(_, q) => params_bytes(&q.parameters),
        }
    }
}

/// Request/reply QoS of the services (rclcpp's services default: reliable,
/// volatile, keep-last 10).
fn service_qos() -> ros2_client::QosProfile {
    wl_msgs::topics::Qos::state(10).writer_profile()
}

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

/// The cruise controller's `guard.*`, followed from its
/// `/parameter_events` by the power optimiser, which validates the
/// setpoints as the controller does: a run-time set of the controller's
/// limits holds for both halves at once. The values are checked as the
/// controller checked them (a [`ParamStore`] of its parameters from the
/// same files); one the files alone make invalid is refused and reported.
pub struct GuardFollower {
    node: String,
    store: ParamStore,
    /// The last announce of the followed node from a writer the core
    /// refused: a restarted controller's, followed once its predecessor's
    /// writer is lost and the lock passes to it.
    held: Option<(wl_node_core::Rx, rcl::ParameterEvent)>,
}

impl GuardFollower {
    /// Follows the controller in the node's own namespace.
    pub fn new(setup: &crate::Setup) -> Result<Self> {
        const CONTROLLER: usize = 2;
        let name = wl_params::NODE_NAMES[CONTROLLER];
        let node = crate::RosArgs::expand(name, &setup.namespace);
        let mut fq = wl_params::NODE_NAMES.map(|n| format!("/{n}"));
        fq[CONTROLLER] = node.clone();
        let none = BTreeMap::new();
        let l = MachineConfig::from_files(&setup.files, &fq, [&none; 4])?;
        let params = l
            .nodes
            .get(CONTROLLER)
            .ok_or_else(|| anyhow!("no parameters for {name}"))?;
        let store = ParamStore::new(CONTROLLER, params, &l.config, &setup.files);
        Ok(Self {
            node,
            store,
            held: None,
        })
    }

    /// The followed node's fully qualified name.
    pub fn node(&self) -> &str {
        &self.node
    }

    /// An event off `/parameter_events`, received `rx`: followed by the
    /// optimiser `core` when it is the followed node's and comes from the
    /// writer the core locked onto (a forged one is refused and reported
    /// by the core).
    pub fn on_event(
        &mut self,
        core: &mut wl_node_core::optimizer::OptimizerCore,
        rx: wl_node_core::Rx,
        e: rcl::ParameterEvent,
    ) {
        if e.node != self.node {
            return;
        }
        if !core.admit_guard_event(rx) {
            if !e.new_parameters.is_empty() {
                self.held = Some((rx, e));
            }
            return;
        }
        if let Some(change) = self.apply(&e) {
            core.on_guard(rx, &self.node, change);
        }
    }

    /// Writers discovery reports gone, at `now`: the core's locks let them
    /// go, and a held announce is tried again (its writer may now take the
    /// lock).
    pub fn on_lost(
        &mut self,
        core: &mut wl_node_core::optimizer::OptimizerCore,
        lost: Vec<wl_node_core::SourceId>,
        now: std::time::Duration,
    ) {
        if lost.is_empty() {
            return;
        }
        for w in lost {
            core.on_writer_lost(w);
        }
        if let Some((rx, e)) = self.held.take() {
            self.on_event(core, wl_node_core::Rx { now, ..rx }, e);
        }
    }

    /// The controller's guard after `e`, when `e` is its event and declares
    /// or changes a `guard.*` key; `Err` with the reason when refused.
    pub fn apply(
        &mut self,
        e: &rcl::ParameterEvent,
    ) -> Option<Result<wl_control::GuardParams, String>> {
        if e.node != self.node {
            return None;
        }
        let guard: Vec<rcl::Parameter> = e
            .new_parameters
            .iter()
            .chain(&e.changed_parameters)
            .filter(|p| p.name.starts_with("guard."))
            .cloned()
            .collect();
        if guard.is_empty() {
            return None;
        }
        let o = self.store.set_atomically(&guard);
        Some(match o.results.iter().find(|r| !r.successful) {
            Some(r) => Err(r.reason.clone()),
            None => Ok(self.store.config.cruise.params.guard.clone()),
        })
    }
}

/// The table of every node's parameters (docs/reference/parameters.md) (from the parameter
/// files and the loader's checks, the one source): type, range or choices,
/// whether it can be set while running, and the file's comment. The
/// machine's keys (`machine.*`, plant_sim only) are one row.
pub fn markdown_table(files: &[ParamFile]) -> Result<String> {
    let names = wl_params::NODE_NAMES.map(|n| format!("/{n}"));
    let none = BTreeMap::new();
    let l = MachineConfig::from_files(files, &names, [&none, &none, &none, &none])?;
    let mut s = String::from(
        "| node | parameter | type | allowed | set at run time | description |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    for (i, node) in wl_params::NODE_NAMES.iter().enumerate() {
        let store = ParamStore::new(i, &l.nodes[i], &l.config, files);
        let mut machine = 0;
        for d in store.descriptors.values() {
            if d.name.starts_with("machine.") {
                machine += 1;
                continue;
            }
            let allowed: Vec<&str> = d
                .additional_constraints
                .split("; ")
                .filter(|c| !c.starts_with("read-only"))
                .collect();
            s.push_str(&format!(
                "| {node} | `{}` | {} | {} | {} | {} |\n",
                d.name,
                type_label(d.type_),
                allowed.join("; ").replace('|', "\\|"),
                if d.read_only { "no" } else { "yes" },
                d.description.replace('|', "\\|")
            ));
        }
        if machine > 0 {
            s.push_str(&format!(
                "| {node} | `machine.*` ({machine} keys) | | as in the file | no | the machine: engine, pump, motor, circuit, vehicle (`/**` in config/iha_machine.yaml, each key with unit and source) |\n"
            ));
        }
    }
    Ok(s)
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn store(index: usize) -> ParamStore {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../..");
        let f = ParamFile::load(&root.join("config/iha_machine.yaml")).unwrap();
        let names = wl_params::NODE_NAMES.map(|n| format!("/{n}"));
        let none = BTreeMap::new();
        let files = [f];
        let l = MachineConfig::from_files(&files, &names, [&none, &none, &none, &none]).unwrap();
        ParamStore::new(index, &l.nodes[index], &l.config, &files)
    }

    fn double(name: &str, v: f64) -> rcl::Parameter {
        rcl::Parameter {
            name: name.into(),
            value: to_msg(&ParamValue::Double(v)),
        }
    }

    #[test]
    fn descriptors_carry_type_range_and_the_file_comment() {
        let s = store(2);
        let d = &s.describe(&["regions.low.kp_per_mps".into()])[0];
        assert_eq!(d.type_, pt::DOUBLE);
        assert!(
            d.description.contains("thesis Table 4"),
            "{}",
            d.description
        );
        assert_eq!(d.floating_point_range[0].to_value, 100.0);
        assert!(!d.read_only);
        let m = &s.describe(&["regions.low.motor_speed_min_rpm".into()])[0];
        assert!(m.description.contains("Table 4"), "{}", m.description);
        assert!(m.additional_constraints.contains("contiguous"));
        let ro = &store(0).describe(&["machine.vehicle.mass_kg".into()])[0];
        assert!(ro.read_only && ro.description.contains("nearly 4 tons"));
        assert_eq!(
            s.describe(&["machine.vehicle.mass_kg".into()])[0].type_,
            pt::NOT_SET,
            "not read by the controller"
        );
        let aw = &s.describe(&["anti_windup".into()])[0];
        assert!(aw
            .additional_constraints
            .contains("back_calculation, conditional, none"));
        assert_eq!(s.describe(&["nope".into()])[0].type_, pt::NOT_SET);
        assert_eq!(s.get_types(&["use_sim_time".into()]), vec![pt::BOOL]);
    }

    #[test]
    fn every_parameter_has_a_description() {
        for i in 0..4 {
            let s = store(i);
            for d in s.descriptors.values() {
                assert!(
                    !d.description.is_empty(),
                    "node {i}: {} undescribed",
                    d.name
                );
            }
        }
    }

    #[test]
    fn a_valid_set_changes_the_config_and_a_bad_one_keeps_the_old_values() {
        let mut s = store(2);
        let o = s.set(&[double("regions.low.kp_per_mps", 1.5)]);
        assert!(o.results[0].successful, "{:?}", o.results);
        assert_eq!(s.config().cruise.params.regions[0].gains.kp, 1.5);
        for (p, why) in [
            (double("regions.low.kp_per_mps", -1.0), "must be in"),
            (double("regions.low.motor_speed_max_rpm", 30.0), "overlap"),
            (
                rcl::Parameter {
                    name: "regions.low.kp_per_mps".into(),
                    value: to_msg(&ParamValue::Integer(2)),
                },
                "wrong parameter type",
            ),
            (double("period_s", 0.02), "read-only"),
            (double("nope", 1.0), "not declared"),
        ] {
            let o = s.set(std::slice::from_ref(&p));
            assert!(!o.results[0].successful, "{}", p.name);
            assert!(o.results[0].reason.contains(why), "{}", o.results[0].reason);
            assert!(o.changed.is_empty());
            assert_eq!(s.config().cruise.params.regions[0].gains.kp, 1.5);
            assert_eq!(
                s.get("regions.low.kp_per_mps"),
                Some(&ParamValue::Double(1.5))
            );
        }
    }

    #[test]
    fn atomic_sets_are_all_or_nothing_and_plain_sets_go_one_by_one() {
        let mut s = store(2);
        // Moving a band edge needs both keys at once.
        let both = [
            double("regions.low.motor_speed_max_rpm", 30.0),
            double("regions.intermediate.motor_speed_min_rpm", 30.0),
        ];
        let o = s.set(&both);
        assert_eq!(
            o.results.iter().map(|r| r.successful).collect::<Vec<_>>(),
            [false, false],
            "one at a time the first overlaps and the second leaves a gap: {:?}",
            o.results
        );
        let mut s = store(2);
        let o = s.set_atomically(&[double("regions.low.kp_per_mps", 2.0), double("ti_s", 1.0)]);
        assert!(!o.results[0].successful);
        assert_eq!(
            s.config().cruise.params.regions[0].gains.kp,
            0.7267,
            "nothing applied"
        );
        let o = s.set_atomically(&both);
        assert!(o.results[0].successful, "{:?}", o.results);
        assert_eq!(o.changed.len(), 2);
        let r = &s.config().cruise.params.regions;
        assert_eq!(r[0].hi_rad_s, r[1].lo_rad_s);
    }

    #[test]
    fn lists_follow_prefix_and_depth() {
        let s = store(2);
        let all = s.list(&[], 0);
        assert!(all.names.contains(&"regions.high.td_s".to_string()));
        let top = s.list(&[], 1);
        assert!(top.names.contains(&"period_s".to_string()));
        assert!(!top.names.iter().any(|n| n.contains('.')));
        let low = s.list(&["regions.low".into()], 1);
        assert_eq!(low.names.len(), 7, "{:?}", low.names);
        assert_eq!(low.prefixes, vec!["regions.low".to_string()]);
    }

    #[test]
    fn the_gate_bounds_a_request_and_the_request_rate() {
        let ms = std::time::Duration::from_millis;
        let mut g = RequestGate::default();
        assert!(g.admit(ms(0), 3, 100).is_ok());
        let big = g.admit(ms(0), 100_000, 7_000_000);
        assert!(matches!(&big, Err(Gated::TooLarge(w)) if w.contains("at most 256 names")));
        assert!(matches!(
            g.admit(ms(0), 10, 70_000),
            Err(Gated::TooLarge(_))
        ));
        // 1000 requests in one second: the burst and the rate pass, the rest is dropped.
        let served = (0..1000)
            .filter(|k| g.admit(ms(1000 + k), 1, 40).is_ok())
            .count() as f64;
        assert!(
            served <= REQUEST_BURST + REQUESTS_PER_S + 1.0,
            "{served} served"
        );
        assert!(served >= REQUESTS_PER_S, "{served} served");
        assert!(g.dropped() >= 900);
        // After a quiet second the rate is back.
        assert!(g.admit(ms(3000), 1, 40).is_ok());
    }

    #[test]
    fn a_run_time_set_gets_the_files_rules_and_names_the_rule() {
        let mut s = store(2);
        for (p, rule) in [
            (
                double("guard.safe_stroke", 1.0),
                "rule safe-stroke-standstill",
            ),
            (
                double("guard.setpoint_min_kmh", -50.0),
                "rule setpoint-reachable",
            ),
            (
                double("guard.setpoint_max_kmh", 43.0),
                "rule setpoint-reachable",
            ),
            // Forward-only strokes under the shipped reverse setpoints.
            (double("stroke_min", 0.0), "rule setpoint-reachable"),
            (double("stroke_min", 2.0), "must be in"),
        ] {
            let o = s.set(std::slice::from_ref(&p));
            assert!(!o.results[0].successful, "{} accepted", p.name);
            assert!(
                o.results[0].reason.contains(rule),
                "{}",
                o.results[0].reason
            );
        }
        assert_eq!(s.config().cruise.params.guard.safe_stroke, 0.0);
        // Forward only, set consistently at once: accepted.
        let o = s.set_atomically(&[
            double("stroke_min", 0.0),
            double("guard.setpoint_min_kmh", 0.0),
        ]);
        assert!(o.results[0].successful, "{:?}", o.results);
        // What the largest request allowed costs the node's loop.
        let many: Vec<_> = (0..MAX_NAMES_PER_REQUEST)
            .map(|i| double("regions.low.kp_per_mps", 0.5 + 1e-3 * i as f64))
            .collect();
        let t = std::time::Instant::now();
        let o = s.set(&many);
        eprintln!(
            "a set of {} parameters took {:.1} ms",
            many.len(),
            t.elapsed().as_secs_f64() * 1e3
        );
        assert!(o.results.iter().all(|r| r.successful));
    }

    #[test]
    fn values_convert_both_ways() {
        for v in [
            ParamValue::Bool(true),
            ParamValue::Integer(-3),
            ParamValue::Double(0.5),
            ParamValue::String("x".into()),
            ParamValue::DoubleArray(vec![1.0, 2.0]),
            ParamValue::StringArray(vec!["a".into()]),
        ] {
            assert_eq!(from_msg(&to_msg(&v)), Some(v));
        }
        assert_eq!(from_msg(&rcl::ParameterValue::default()), None);
    }
}
