//! Calls to other nodes' services and actions with bounded waits: a request
//! is re-sent while the server is not yet matched (ros2-client has no
//! timeout of its own, and the first call after discovery can stall for
//! seconds), and a result that never comes is an error, not a hang.

use std::time::Duration;

use retrieval_msgs::RosAction;
use ros2_client::dds::Client;

use crate::node::ActionClientOf;

/// Sends `goal` (up to four tries of 8 s while the server is not yet
/// matched) and waits up to `timeout` seconds for its result. `what` names
/// the server in the errors.
pub async fn call_action<A: RosAction>(
    client: &ActionClientOf<A>,
    goal: A::Goal,
    timeout: f64,
    what: &str,
) -> Result<A::Result, String> {
    let mut id = None;
    for _ in 0..4 {
        match tokio::time::timeout(Duration::from_secs(8), client.async_send_goal(goal.clone()))
            .await
        {
            Ok(Ok((gid, resp))) if resp.accepted => {
                id = Some(gid);
                break;
            }
            Ok(Ok(_)) => return Err(format!("{what} refused the goal")),
            Ok(Err(e)) => return Err(format!("cannot reach {what}: {e:?}")),
            Err(_) => continue,
        }
    }
    let Some(id) = id else {
        return Err(format!("{what} does not answer"));
    };
    match tokio::time::timeout(
        Duration::from_secs_f64(timeout),
        client.async_request_result(id),
    )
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
