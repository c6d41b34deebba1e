//! Counters of accepted and rejected input, published on `/diagnostics`
//! (`diagnostic_msgs/DiagnosticArray`), so a user or a test can see that a
//! node dropped a malformed message, why, and that it still accepts good ones.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use retrieval_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use retrieval_msgs::std_msgs::Header;
use ros2_client::Publisher;

use crate::log::Logger;

/// Per-input counters of one node.
#[derive(Debug, Clone, Default)]
pub struct InputHealth {
    /// Messages accepted.
    pub accepted: u64,
    /// Messages rejected.
    pub rejected: u64,
    /// Why the last message was rejected.
    pub last_rejection: String,
}

impl InputHealth {
    /// Records an accepted message.
    pub fn accept(&mut self) {
        self.accepted += 1;
    }
    /// Records a rejected message and why.
    pub fn reject(&mut self, reason: impl Into<String>) {
        self.rejected += 1;
        self.last_rejection = reason.into();
    }
    /// The status entry `node: input`.
    pub fn status(&self, node: &str, input: &str) -> DiagnosticStatus {
        DiagnosticStatus {
            level: if self.rejected > 0 {
                DiagnosticStatus::WARN
            } else {
                DiagnosticStatus::OK
            },
            name: format!("{node}: {input}"),
            message: if self.rejected == 0 {
                "ok".into()
            } else {
                format!("last rejected: {}", self.last_rejection)
            },
            hardware_id: node.to_string(),
            values: vec![
                KeyValue {
                    key: "accepted".into(),
                    value: self.accepted.to_string(),
                },
                KeyValue {
                    key: "rejected".into(),
                    value: self.rejected.to_string(),
                },
                KeyValue {
                    key: "last_rejection".into(),
                    value: self.last_rejection.clone(),
                },
            ],
        }
    }
}

/// Rejections of one input logged at once before the log is rationed.
const LOG_BURST: f64 = 10.0;

/// The input counters of one node, shared by the tasks that read its inputs
/// ([`crate::RosNode::health`]). Every rejection is counted and logged as a
/// warning naming the input and the reason: the first ten of an input at
/// once, then one a second with the number not logged since, so a flood of
/// bad samples cannot flood the log. The statuses go to `/diagnostics` every
/// second, and at once (at most every 100 ms) after a rejection.
pub struct Health {
    node: String,
    logger: Logger,
    publisher: Publisher<DiagnosticArray>,
    state: Mutex<HealthState>,
}

#[derive(Default)]
struct HealthState {
    inputs: BTreeMap<String, InputHealth>,
    /// Per input: log tokens, when they were last refilled, rejections not logged.
    budget: BTreeMap<String, (f64, Instant, u64)>,
    last_publish: Option<Instant>,
}

impl Health {
    /// Counters of `node`'s inputs published by `publisher`; a task
    /// publishes them every second while the returned handle lives.
    pub fn new(node: &str, logger: Logger, publisher: Publisher<DiagnosticArray>) -> Arc<Self> {
        let health = Arc::new(Self {
            node: node.to_string(),
            logger,
            publisher,
            state: Mutex::new(HealthState::default()),
        });
        let weak = Arc::downgrade(&health);
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(Duration::from_secs(1));
            loop {
                tick.tick().await;
                let Some(h) = weak.upgrade() else { break };
                h.publish();
            }
        });
        health
    }

    /// Counts a good message on `input`.
    pub fn accept(&self, input: &str) {
        if let Ok(mut s) = self.state.lock() {
            s.inputs.entry(input.to_string()).or_default().accept();
        }
    }

    /// Counts a message on `input` dropped for `reason`, logs it (rationed)
    /// and publishes the counters.
    pub fn reject(&self, input: &str, reason: impl Into<String>) {
        let reason = reason.into();
        let now = Instant::now();
        let (log, unlogged, publish) = {
            let Ok(mut s) = self.state.lock() else { return };
            s.inputs
                .entry(input.to_string())
                .or_default()
                .reject(reason.clone());
            let b = s
                .budget
                .entry(input.to_string())
                .or_insert((LOG_BURST, now, 0));
            b.0 = (b.0 + now.duration_since(b.1).as_secs_f64()).min(LOG_BURST);
            b.1 = now;
            let (log, unlogged) = if b.0 >= 1.0 {
                b.0 -= 1.0;
                (true, std::mem::take(&mut b.2))
            } else {
                b.2 += 1;
                (false, 0)
            };
            let publish = s
                .last_publish
                .is_none_or(|t| now.duration_since(t) >= Duration::from_millis(100));
            (log, unlogged, publish)
        };
        if log {
            if unlogged > 0 {
                crate::warn!(
                    self.logger,
                    "{input}: dropped: {reason} ({unlogged} more dropped since the last one logged)"
                );
            } else {
                crate::warn!(self.logger, "{input}: dropped: {reason}");
            }
        }
        if publish {
            self.publish();
        }
    }

    /// One sample of `input` as a subscription stream yields it: the
    /// message when it decoded and `problem` finds nothing wrong with it
    /// (counted as accepted), else `None`, the sample counted as rejected
    /// with the reason (`what` names the kind of message for one that did
    /// not decode).
    pub fn checked<M, I, E: std::fmt::Debug>(
        &self,
        input: &str,
        what: &str,
        item: Result<(M, I), E>,
        problem: impl FnOnce(&M) -> Option<String>,
    ) -> Option<M> {
        match item {
            Ok((m, _)) => match problem(&m) {
                None => {
                    self.accept(input);
                    Some(m)
                }
                Some(why) => {
                    self.reject(input, why);
                    None
                }
            },
            Err(e) => {
                self.reject(input, format!("undecodable {what}: {e:?}"));
                None
            }
        }
    }

    /// A request or goal of `input` as its server yields it: the request
    /// when it decoded (counted as accepted; a request that decoded is
    /// answered, even when refused), else `None`, counted as rejected with
    /// the reason ("undecodable `what`: ...").
    pub fn decoded<T, E: std::fmt::Debug>(
        &self,
        input: &str,
        what: &str,
        item: Result<T, E>,
    ) -> Option<T> {
        match item {
            Ok(t) => {
                self.accept(input);
                Some(t)
            }
            Err(e) => {
                self.reject(input, format!("undecodable {what}: {e:?}"));
                None
            }
        }
    }

    /// The counters of `input` (zero when it saw nothing).
    pub fn of(&self, input: &str) -> InputHealth {
        self.state
            .lock()
            .ok()
            .and_then(|s| s.inputs.get(input).cloned())
            .unwrap_or_default()
    }

    fn publish(&self) {
        let statuses = {
            let Ok(mut s) = self.state.lock() else { return };
            s.last_publish = Some(Instant::now());
            s.inputs
                .iter()
                .map(|(input, h)| h.status(&self.node, input))
                .collect::<Vec<_>>()
        };
        if !statuses.is_empty() {
            let _ = self.publisher.publish(array(statuses));
        }
    }
}

/// A `DiagnosticArray` of the given statuses, stamped now.
pub fn array(statuses: Vec<DiagnosticStatus>) -> DiagnosticArray {
    DiagnosticArray {
        header: Header::now(""),
        status: statuses,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_reason() {
        let mut h = InputHealth::default();
        h.accept();
        h.reject("bad encoding");
        let s = h.status("seg", "subscans");
        assert_eq!(s.level, DiagnosticStatus::WARN);
        assert_eq!(s.values[0].value, "1");
        assert_eq!(s.values[1].value, "1");
        assert!(s.message.contains("bad encoding"));
    }
}
