//! [`RosNode`]: a ros2-client node set up the way every node of the system
//! needs it: domain from `ROS_DOMAIN_ID`, name and namespace from the command
//! line, parameters loaded and declared, remaps applied to every topic,
//! service and action name, logging to stderr and `/rosout`, a spinner, and a
//! clean stop on SIGINT/SIGTERM.

use std::path::{Path, PathBuf};

use retrieval_msgs::{RosAction, RosService, RosType};
use ros2_client::{
    AsyncActionServer, Context, ContextOptions, Message, Name, NodeName, NodeOptions, QosProfile,
    ServiceMapping,
    action::ActionClient,
    dds::{Client, Publisher, Server, Subscription},
};
use thiserror::Error;

use crate::args::{self, ArgsError, RosArgs};
use crate::log::{Level, Logger};
use crate::params::{NodeParams, ParamError, ParamStore};

/// The async server of action `A`.
pub type ActionServerOf<A> =
    AsyncActionServer<<A as RosAction>::Goal, <A as RosAction>::Result, <A as RosAction>::Feedback>;
/// The client of action `A`.
pub type ActionClientOf<A> =
    ActionClient<<A as RosAction>::Goal, <A as RosAction>::Result, <A as RosAction>::Feedback>;

/// Why a node could not start or create an endpoint.
#[derive(Debug, Error)]
pub enum NodeError {
    /// Bad command line.
    #[error("command line: {0}")]
    Args(#[from] ArgsError),
    /// Bad parameters.
    #[error("parameters: {0}")]
    Params(#[from] ParamError),
    /// `ROS_DOMAIN_ID` is not a number in 0..=232.
    #[error("ROS_DOMAIN_ID={0:?} is not a domain id in 0..=232")]
    Domain(String),
    /// A name that ROS does not accept.
    #[error("bad name {name:?}: {reason}")]
    Name {
        /// The name.
        name: String,
        /// Why.
        reason: String,
    },
    /// The middleware refused.
    #[error("middleware: {0}")]
    Create(String),
}

fn create_err(e: impl std::fmt::Debug) -> NodeError {
    NodeError::Create(format!("{e:?}"))
}

/// The domain id from `ROS_DOMAIN_ID` (0 when unset or empty).
pub fn domain_from_env() -> Result<u16, NodeError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => s
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or(NodeError::Domain(s)),
    }
}

/// Where `config/<node>.yaml` is looked for: `$RETRIEVAL_CONFIG_DIR`, else
/// the `config/` folder of the workspace the binary was built in.
pub fn default_config_dir() -> Option<PathBuf> {
    if let Ok(d) = std::env::var("RETRIEVAL_CONFIG_DIR") {
        return Some(PathBuf::from(d));
    }
    let exe = std::env::current_exe().ok()?;
    // target/<profile>/<binary> -> the workspace root
    let root = exe.parent()?.parent()?.parent()?;
    let dir = root.join("config");
    dir.is_dir().then_some(dir)
}

/// Expands a ROS name relative to `namespace` and node `base` (`~` = private).
pub fn expand_name(name: &str, namespace: &str, base: &str) -> String {
    let ns = namespace.trim_end_matches('/');
    if let Some(rest) = name.strip_prefix("~/") {
        format!("{ns}/{base}/{rest}")
    } else if name == "~" {
        format!("{ns}/{base}")
    } else if name.starts_with('/') {
        name.to_string()
    } else {
        format!("{ns}/{name}")
    }
}

/// A running node of the retrieval system.
pub struct RosNode<P: NodeParams> {
    /// The ros2-client node.
    pub node: ros2_client::Node,
    /// The node's parameters.
    pub params: ParamStore<P>,
    /// The node's logger.
    pub logger: Logger,
    /// The node's clock (simulated under `use_sim_time`).
    pub clock: crate::clock::Clock,
    args: RosArgs,
    namespace: String,
    base_name: String,
    _context: Context,
}

impl<P: NodeParams> std::fmt::Debug for RosNode<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RosNode")
            .field("name", &self.fully_qualified_name())
            .finish()
    }
}

impl<P: NodeParams> RosNode<P> {
    /// Starts a node from the process's command line and environment.
    pub fn start(default_name: &str) -> Result<Self, NodeError> {
        Self::from_args(default_name, std::env::args().skip(1).collect())
    }

    /// Starts a node from an explicit command line (without the program name).
    pub fn from_args(default_name: &str, argv: Vec<String>) -> Result<Self, NodeError> {
        let args = args::parse(argv)?;
        let base_name = args
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let namespace = args::normalize_namespace(
            &args
                .namespace
                .clone()
                .or_else(|| std::env::var("ROS_NAMESPACE").ok())
                .unwrap_or_default(),
        );
        let fq = expand_name(&base_name, &namespace, &base_name);
        let explicit: Vec<PathBuf> = args.params_files.iter().map(PathBuf::from).collect();
        let same_file = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => a == b,
        };
        let mut files: Vec<PathBuf> = Vec::new();
        // Parameter descriptions: the comments of the shipped config file.
        let mut descriptions = std::collections::BTreeMap::new();
        if let Some(dir) = default_config_dir() {
            let f = dir.join(format!("{default_name}.yaml"));
            if let Ok(text) = std::fs::read_to_string(&f) {
                descriptions = crate::describe::descriptions_from_yaml(&text);
            }
            // A file also given with --params-file is read once, at its place there.
            if f.is_file() && !explicit.iter().any(|e| same_file(e, &f)) {
                files.push(f);
            }
        }
        files.extend(explicit);
        let file_refs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
        let params = ParamStore::<P>::load(&base_name, &fq, &file_refs, &args.params)?;

        let domain = domain_from_env()?;
        retrieval_msgs::register_type_hashes();
        // ROS_AUTOMATIC_DISCOVERY_RANGE and ROS_STATIC_PEERS, as rcl reads them.
        let (range, peers, discovery_warnings) = ros2_client::discovery_settings_from_env();
        let context = Context::with_options(
            ContextOptions::new()
                .domain_id(domain)
                .discovery_range(range)
                .static_peers(peers.clone()),
        )
        .map_err(create_err)?;
        let mut options = NodeOptions::new()
            .enable_rosout(true)
            .start_parameter_services(true);
        for (name, value) in params.declarations()? {
            options = options.declare_parameter(&name, value);
        }
        if let Some(sim) = params.use_sim_time() {
            options = options.declare_parameter(
                crate::params::USE_SIM_TIME,
                ros2_client::ParameterValue::Boolean(sim),
            );
        }
        for descriptor in params.descriptors(&descriptions)? {
            options = options.describe_parameter(descriptor);
        }
        let check = params.clone();
        let apply = params.clone();
        options = options
            .parameter_validator(Box::new(move |name, value| check.check(name, value)))
            .parameter_set_action(Box::new(move |name, value| apply.apply(name, value)));
        let node_name = NodeName::new(&namespace, &base_name).map_err(|e| NodeError::Name {
            name: fq.clone(),
            reason: format!("{e:?}"),
        })?;
        let node = context.new_node(node_name, options).map_err(create_err)?;
        let level = args
            .log_level
            .as_deref()
            .and_then(Level::parse)
            .unwrap_or(Level::Info);
        let logger = Logger::with_rosout(&base_name, node.logging_handle(), level);
        crate::log::forward_library_logs(&base_name);
        let clock = crate::clock::Clock::new(node.clock());
        {
            // Message stamps follow the node's clock.
            let c = clock.clone();
            retrieval_msgs::set_clock(move || c.now_nanos());
        }
        let mut this = Self {
            node,
            params,
            logger,
            clock,
            args,
            namespace,
            base_name,
            _context: context,
        };
        let spinner = this.node.spinner().map_err(create_err)?;
        tokio::spawn(async move {
            let _ = spinner.spin().await;
        });
        for w in &discovery_warnings {
            crate::warn!(this.logger, "{w}");
        }
        let peers: Vec<String> = peers.iter().map(ToString::to_string).collect();
        crate::info!(
            this.logger,
            "node {} started on ROS domain {domain}, discovery range {}{}",
            this.fully_qualified_name(),
            range.name(),
            if peers.is_empty() {
                String::new()
            } else {
                format!(", static peers {}", peers.join(";"))
            }
        );
        Ok(this)
    }

    /// `/namespace/name`.
    pub fn fully_qualified_name(&self) -> String {
        expand_name(&self.base_name, &self.namespace, &self.base_name)
    }

    /// The node's base name.
    pub fn base_name(&self) -> &str {
        &self.base_name
    }

    /// Arguments outside `--ros-args`.
    pub fn other_args(&self) -> &[String] {
        &self.args.other
    }

    /// A topic, service or action name, expanded and remapped (`-r from:=to`
    /// matches the name as written or fully expanded).
    pub fn resolve(&self, name: &str) -> Result<Name, NodeError> {
        let expanded = expand_name(name, &self.namespace, &self.base_name);
        let remapped = self
            .args
            .remaps
            .iter()
            .find(|(from, _)| {
                from == name || expand_name(from, &self.namespace, &self.base_name) == expanded
            })
            .map(|(_, to)| expand_name(to, &self.namespace, &self.base_name))
            .unwrap_or(expanded);
        Name::parse(&remapped).map_err(|e| NodeError::Name {
            name: remapped.clone(),
            reason: format!("{e:?}"),
        })
    }

    /// The DDS topic of `T` at `topic`, resolved and remapped.
    fn topic<T: RosType>(
        &self,
        topic: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, NodeError> {
        let name = self.resolve(topic)?;
        self.node
            .create_topic(&name, T::message_type_name(), qos)
            .map_err(create_err)
    }

    /// A publisher of `T` on `topic`.
    pub fn publisher<T: Message + RosType>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Publisher<T>, NodeError> {
        let t = self.topic::<T>(topic, &qos)?;
        self.node
            .create_publisher(&t, Some(qos))
            .map_err(create_err)
    }

    /// The counters of this node's inputs, published on `/diagnostics`
    /// ([`crate::diagnostics::Health`]).
    pub fn health(&mut self) -> Result<std::sync::Arc<crate::diagnostics::Health>, NodeError> {
        let publisher = self.publisher::<retrieval_msgs::diagnostic_msgs::DiagnosticArray>(
            "/diagnostics",
            crate::qos::diagnostics(),
        )?;
        Ok(crate::diagnostics::Health::new(
            &self.base_name,
            self.logger.clone(),
            publisher,
        ))
    }

    /// A subscription to `T` on `topic`.
    pub fn subscription<T: Message + RosType + 'static>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Subscription<T>, NodeError> {
        let t = self.topic::<T>(topic, &qos)?;
        self.node
            .create_subscription(&t, Some(qos))
            .map_err(create_err)
    }

    /// A server of service `S` at `name`.
    pub fn server<S: RosService>(
        &mut self,
        name: &str,
    ) -> Result<Server<S::Request, S::Response>, NodeError> {
        let n = self.resolve(name)?;
        let q = crate::qos::services();
        self.node
            .create_server::<S::Request, S::Response>(
                ServiceMapping::Enhanced,
                &n,
                &S::service_type_name(),
                q.clone(),
                q,
            )
            .map_err(create_err)
    }

    /// A client of service `S` at `name`.
    pub fn client<S: RosService>(
        &mut self,
        name: &str,
    ) -> Result<Client<S::Request, S::Response>, NodeError> {
        let n = self.resolve(name)?;
        let q = crate::qos::services();
        self.node
            .create_client::<S::Request, S::Response>(
                ServiceMapping::Enhanced,
                &n,
                &S::service_type_name(),
                q.clone(),
                q,
            )
            .map_err(create_err)
    }

    /// A server of action `A` at `name`.
    pub fn action_server<A: RosAction>(
        &mut self,
        name: &str,
    ) -> Result<ActionServerOf<A>, NodeError> {
        let n = self.resolve(name)?;
        let server = self
            .node
            .create_action_server::<A::Goal, A::Result, A::Feedback>(
                ServiceMapping::Enhanced,
                &n,
                &A::action_type_name(),
                crate::qos::action_server(),
            )
            .map_err(create_err)?;
        Ok(AsyncActionServer::new(server))
    }

    /// A client of action `A` at `name`.
    pub fn action_client<A: RosAction>(
        &mut self,
        name: &str,
    ) -> Result<ActionClientOf<A>, NodeError> {
        let n = self.resolve(name)?;
        self.node
            .create_action_client::<A::Goal, A::Result, A::Feedback>(
                ServiceMapping::Enhanced,
                &n,
                &A::action_type_name(),
                crate::qos::action_client(),
            )
            .map_err(create_err)
    }

    /// Stops the spinner (before the node is dropped, so RustDDS does not
    /// log errors about a vanished spinner) and logs the stop.
    pub fn stop(self) {
        crate::info!(self.logger, "node {} stopping", self.fully_qualified_name());
        self.node.stop_spinner();
    }
}

/// Resolves when the process receives SIGINT or SIGTERM.
pub async fn shutdown_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        match (
            signal(SignalKind::interrupt()),
            signal(SignalKind::terminate()),
        ) {
            (Ok(mut int), Ok(mut term)) => {
                tokio::select! {
                    _ = int.recv() => {}
                    _ = term.recv() => {}
                }
            }
            _ => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn name_expansion() {
        assert_eq!(expand_name("scans", "/", "gus"), "/scans");
        assert_eq!(expand_name("scans", "/lab", "gus"), "/lab/scans");
        assert_eq!(expand_name("~/status", "/lab", "gus"), "/lab/gus/status");
        assert_eq!(expand_name("/abs", "/lab", "gus"), "/abs");
    }
}
