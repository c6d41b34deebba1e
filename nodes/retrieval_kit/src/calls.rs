//! Calls to other nodes' services and actions with bounded waits: a request
//! is re-sent while the server is not yet matched (ros2-client has no
//! timeout of its own), and a result that never comes is an error, not a
//! hang. A goal
//! re-sent because its answer was late is not started twice: the first one
//! is found and kept.

use std::time::{Duration, Instant};

use retrieval_msgs::RosAction;
use ros2_client::action::GoalId;
use ros2_client::dds::Client;

use crate::node::ActionClientOf;

/// Sends `goal`: up to four tries of 8 s while the server is not yet
/// matched. The goal id is chosen before the answer, so when an answer that
/// came late or never made a retry meet a refusal ("busy"), the earlier goal
/// is looked up in the server's status list and its id returned.
pub async fn send_goal<A: RosAction>(
    client: &ActionClientOf<A>,
    goal: A::Goal,
    what: &str,
) -> Result<GoalId, String> {
    let mut sent = Vec::new();
    for _ in 0..4 {
        let (req, gid) = client
            .send_goal(goal.clone())
            .map_err(|e| format!("cannot reach {what}: {e:?}"))?;
        sent.push(gid);
        let deadline = Instant::now() + Duration::from_secs(8);
        let mut answer = None;
        while answer.is_none() && Instant::now() < deadline {
            match client.receive_goal_response(req) {
                Ok(Some(r)) => answer = Some(r),
                Ok(None) => tokio::time::sleep(Duration::from_millis(20)).await,
                Err(e) => return Err(format!("cannot reach {what}: {e:?}")),
            }
        }
        match answer {
            Some(r) if r.accepted => return Ok(gid),
            Some(_) => {
                return running_goal::<A>(client, &sent[..sent.len() - 1])
                    .await
                    .ok_or_else(|| format!("{what} refused the goal"));
            }
            None => {}
        }
    }
    Err(format!("{what} does not answer"))
}

/// Which of `ours` the action server lists in its status (within 5 s).
async fn running_goal<A: RosAction>(client: &ActionClientOf<A>, ours: &[GoalId]) -> Option<GoalId> {
    if ours.is_empty() {
        return None;
    }
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        if let Ok(Ok(status)) =
            tokio::time::timeout(Duration::from_secs(1), client.async_receive_status()).await
            && let Some(s) = status
                .status_list
                .iter()
                .find(|s| ours.contains(&s.goal_info.goal_id))
        {
            return Some(s.goal_info.goal_id);
        }
    }
    None
}

/// Sends `goal` ([`send_goal`]) and waits up to `timeout` seconds of node
/// time (`clock`: simulated under `use_sim_time`) for its result. `what`
/// names the server in the errors.
pub async fn call_action<A: RosAction>(
    client: &ActionClientOf<A>,
    goal: A::Goal,
    clock: &crate::clock::Clock,
    timeout: f64,
    what: &str,
) -> Result<A::Result, String> {
    let id = send_goal::<A>(client, goal, what).await?;
    match clock
        .timeout(timeout, client.async_request_result(id))
        .await
    {
        Ok(Ok((_, r))) => Ok(r),
        Ok(Err(e)) => Err(format!("no result from {what}: {e:?}")),
        Err(_) => Err(format!("{what} did not finish within {timeout:.0} s")),
    }
}

/// Calls a service: up to four tries of 8 s each.
pub async fn call_service<
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
>(
    client: &Client<Req, Resp>,
    req: Req,
    what: &str,
) -> Result<Resp, String> {
    for _ in 0..4 {
        match tokio::time::timeout(
            Duration::from_secs(8),
            client.async_call_service(req.clone()),
        )
        .await
        {
            Ok(Ok(r)) => return Ok(r),
            Ok(Err(e)) => return Err(format!("{what}: {e:?}")),
            Err(_) => continue,
        }
    }
    Err(format!("{what} does not answer"))
}
