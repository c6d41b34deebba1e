//! The node's clock: the system time, or under `use_sim_time` the simulated
//! time of `/clock` (`rosgraph_msgs/msg/Clock`) that the simulator, or
//! `ros2 bag play --clock`, publishes. Message stamps ([`retrieval_msgs`]'s
//! `Header::now`) follow it, and so do the waits and timeouts of the
//! coordinators, so one clock drives the whole cell.

use std::future::Future;
use std::time::Duration;

/// How often a wait on simulated time looks at the clock (wall time).
const SIM_POLL: Duration = Duration::from_millis(5);

/// A node's clock ([`crate::RosNode::clock`]).
#[derive(Clone, Debug)]
pub struct Clock {
    inner: ros2_client::NodeClock,
}

/// A wait that ran out of node time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Elapsed;

impl Clock {
    pub(crate) fn new(inner: ros2_client::NodeClock) -> Self {
        Self { inner }
    }

    /// Nanoseconds since the epoch (of the simulation, under `use_sim_time`).
    pub fn now_nanos(&self) -> i64 {
        self.inner.now().to_nanos()
    }

    /// Whether the node follows `/clock`.
    pub fn is_simulated(&self) -> bool {
        self.inner.is_simulated()
    }

    /// Sleeps `secs` seconds of node time. Under simulated time the wait
    /// starts with the first `/clock` sample and follows its pace.
    pub async fn sleep(&self, secs: f64) {
        if !self.is_simulated() {
            tokio::time::sleep(Duration::from_secs_f64(secs.max(0.0))).await;
            return;
        }
        let mut start = self.now_nanos();
        while start == 0 && self.is_simulated() {
            tokio::time::sleep(SIM_POLL).await;
            start = self.now_nanos();
        }
        #[allow(clippy::cast_possible_truncation)]
        let deadline = start.saturating_add((secs.max(0.0) * 1e9) as i64);
        while self.is_simulated() && self.now_nanos() < deadline {
            tokio::time::sleep(SIM_POLL).await;
        }
    }

    /// Runs `fut` for at most `secs` seconds of node time.
    pub async fn timeout<F: Future>(&self, secs: f64, fut: F) -> Result<F::Output, Elapsed> {
        tokio::select! {
            out = fut => Ok(out),
            () = self.sleep(secs) => Err(Elapsed),
        }
    }

    /// `secs` of simulated time as this node waits for it: unchanged under
    /// `use_sim_time` (the clock keeps the simulator's pace), else divided
    /// by `time_scale`, the pace this node was told the simulator runs at.
    pub fn scaled(&self, secs: f64, time_scale: f64) -> f64 {
        if self.is_simulated() {
            secs
        } else {
            secs / time_scale
        }
    }
}
