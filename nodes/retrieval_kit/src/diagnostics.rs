//! Counters of accepted and rejected input, published on `/diagnostics`
//! (`diagnostic_msgs/DiagnosticArray`), so a user or a test can see that a
//! node dropped a malformed message, why, and that it still accepts good ones.

use retrieval_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use retrieval_msgs::std_msgs::Header;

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
