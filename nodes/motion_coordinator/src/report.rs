//! The run report of a retrieval: what was attempted, what happened, and
//! the time spent per stage, as markdown.

use std::fmt::Write as _;

/// One attempt of the loop.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Attempt {
    /// Scene (subscan set) it was planned from.
    pub set_id: u32,
    /// Target object id in that scene.
    pub object_id: u32,
    /// Grasp and approach, as text.
    pub grasp: String,
    /// Outcome, as text.
    pub outcome: String,
    /// Detail.
    pub message: String,
}

/// The whole run.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct RunReport {
    /// Scene file or region, for the title.
    pub title: String,
    /// Attempts in order.
    pub attempts: Vec<Attempt>,
    /// Objects removed.
    pub removed: u32,
    /// Anomalies detected (unexpected or lost contact).
    pub anomalies: u32,
    /// Scans after the first.
    pub rescans: u32,
    /// Seconds per stage: scanning, segmenting, planning, executing.
    pub stage_seconds: [f64; 4],
    /// Objects left and why (object 0: a region too small to be an object).
    pub left: Vec<(u32, String)>,
    /// Where the scan cut an object off and the region grew to see it whole.
    pub looks: Vec<String>,
    /// Figures written by the nodes, relative to the report.
    pub figures: Vec<String>,
    /// How it ended.
    pub verdict: String,
}

impl RunReport {
    /// The report as JSON (for programs: the clutter benchmark reads it).
    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// The report as markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# Retrieval run: {}\n", self.title);
        let _ = writeln!(s, "**{}**\n", self.verdict);
        let _ = writeln!(
            s,
            "| objects removed | attempts | anomalies | rescans |\n|---|---|---|---|\n| {} | {} | {} | {} |\n",
            self.removed,
            self.attempts.len(),
            self.anomalies,
            self.rescans
        );
        let _ = writeln!(
            s,
            "## Time per stage\n\n| scanning | segmenting | planning | executing |\n|---|---|---|---|"
        );
        let [a, b, c, d] = self.stage_seconds;
        let _ = writeln!(s, "| {a:.1} s | {b:.1} s | {c:.2} s | {d:.1} s |\n");
        let _ = writeln!(
            s,
            "## Attempts\n\n| # | scene | object | grasp | outcome | detail |\n|---|---|---|---|---|---|"
        );
        for (i, t) in self.attempts.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                i + 1,
                t.set_id,
                t.object_id,
                t.grasp,
                t.outcome,
                t.message.replace('|', "/")
            );
        }
        if !self.looks.is_empty() {
            let _ = writeln!(s, "\n## Looking again\n");
            for l in &self.looks {
                let _ = writeln!(s, "- {l}");
            }
        }
        if !self.left.is_empty() {
            let _ = writeln!(
                s,
                "\n## Left on the table\n\n| object | reason |\n|---|---|"
            );
            for (id, why) in &self.left {
                let id = if *id == 0 {
                    "-".to_string()
                } else {
                    id.to_string()
                };
                let _ = writeln!(s, "| {id} | {} |", why.replace('|', "/"));
            }
        }
        if !self.figures.is_empty() {
            let _ = writeln!(s, "\n## Figures\n");
            for f in &self.figures {
                let _ = writeln!(s, "![{f}]({f})\n");
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_lists_attempts_and_what_was_left() {
        let r = RunReport {
            title: "demo".into(),
            attempts: vec![Attempt {
                set_id: 3,
                object_id: 1,
                grasp: "cylindrical, top".into(),
                outcome: "succeeded".into(),
                message: "ok".into(),
            }],
            removed: 1,
            left: vec![(2, "too large for the hand".into())],
            verdict: "region clear of graspable objects".into(),
            ..Default::default()
        };
        let md = r.markdown();
        assert!(md.contains("| 1 | 3 | 1 | cylindrical, top | succeeded | ok |"));
        assert!(md.contains("| 2 | too large for the hand |"));
    }
}
