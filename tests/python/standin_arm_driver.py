#!/usr/bin/env python3
"""A stand-in arm driver, written apart from the simulator, as ros2_control
presents a position-controlled arm: `joint_trajectory_controller` serves
`control_msgs/action/FollowJointTrajectory` on
`joint_trajectory_controller/follow_joint_trajectory` and
`joint_state_broadcaster` publishes `sensor_msgs/JointState` on
`joint_states`. Kinematics only: the arm is where the trajectory says, no
dynamics, no collision. Its joints are named `joints`; it starts at
`initial_positions`; it samples the trajectory every `1 / rate_hz` seconds
of node time (run it with `use_sim_time:=true` beside the simulator), from
rest at its current positions, linearly between points with positions only
and by cubic Hermite splines between points with velocities. A goal naming
other joints is aborted with INVALID_JOINTS, one while a trajectory runs is
rejected, a cancel stops the arm where it is.

    python3 standin_arm_driver.py --ros-args -r __ns:=/puma_hand \\
        -p use_sim_time:=true -p "joints:=[j1, j2, j3, j4, j5, j6]" \\
        -p "initial_positions:=[...]"
"""
import threading

import rclpy
from control_msgs.action import FollowJointTrajectory
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Header


def seconds(d):
    return d.sec + d.nanosec * 1e-9


def sample(points, start, t):
    """Positions at `t` s: from rest at `start` through `points`
    [(t, q, v or None)], at rest on the last one after it."""
    prev = (0.0, start, [0.0] * len(start))
    for p in points:
        if t < p[0]:
            t0, q0, v0 = prev
            t1, q1, v1 = p
            h = t1 - t0
            s = (t - t0) / h
            if v0 is None or v1 is None:
                return [a + (b - a) * s for a, b in zip(q0, q1)]
            out = []
            for a, b, va, vb in zip(q0, q1, v0, v1):
                va, vb = va * h, vb * h
                c2 = 3 * (b - a) - 2 * va - vb
                c3 = -2 * (b - a) + va + vb
                out.append(a + va * s + c2 * s * s + c3 * s ** 3)
            return out
        prev = p
    return list(points[-1][1])


class Driver(Node):
    def __init__(self):
        super().__init__("standin_arm_driver")
        self.names = list(self.declare_parameter("joints", [f"joint_{i}" for i in range(1, 7)]).value)
        self.q = [float(v) for v in self.declare_parameter("initial_positions", [0.0] * 6).value]
        rate = float(self.declare_parameter("rate_hz", 25.0).value)
        if len(self.q) != len(self.names):
            raise ValueError(f"{len(self.q)} initial_positions for {len(self.names)} joints")
        self.lock = threading.Lock()
        self.active = None
        self.states = self.create_publisher(JointState, "joint_states", 10)
        # Goals wait in their own threads; the control loop is one thread of
        # its own, so its joint states go out in order.
        self.server = ActionServer(
            self, FollowJointTrajectory, "joint_trajectory_controller/follow_joint_trajectory",
            execute_callback=self.execute, goal_callback=self.on_goal,
            cancel_callback=lambda _: CancelResponse.ACCEPT, callback_group=ReentrantCallbackGroup())
        self.create_timer(1.0 / rate, self.tick, callback_group=MutuallyExclusiveCallbackGroup())

    def on_goal(self, _goal):
        with self.lock:
            return GoalResponse.REJECT if self.active else GoalResponse.ACCEPT

    def tick(self):
        now = self.get_clock().now()
        with self.lock:
            run = self.active
            if run is not None:
                t = (now - run["start"]).nanoseconds * 1e-9
                if run["handle"].is_cancel_requested:
                    run["end"] = "canceled"
                else:
                    self.q = sample(run["points"], run["from"], t)
                    if t >= run["points"][-1][0]:
                        run["end"] = "done"
                if "end" in run:
                    self.active = None
                    run["event"].set()
            q = list(self.q)
        self.states.publish(JointState(header=Header(stamp=now.to_msg()), name=self.names, position=q))

    def execute(self, handle):
        tr = handle.request.trajectory
        result = FollowJointTrajectory.Result()
        if sorted(tr.joint_names) != sorted(self.names) or not tr.points:
            handle.abort()
            result.error_code = FollowJointTrajectory.Result.INVALID_JOINTS
            result.error_string = f"joints {list(tr.joint_names)} are not {self.names}"
            return result
        order = [list(tr.joint_names).index(n) for n in self.names]
        points = []
        for p in tr.points:
            q = [p.positions[i] for i in order]
            v = [p.velocities[i] for i in order] if len(p.velocities) == len(order) else None
            points.append((seconds(p.time_from_start), q, v))
        event = threading.Event()
        with self.lock:
            self.active = {"points": points, "from": list(self.q), "start": self.get_clock().now(),
                           "handle": handle, "event": event}
        event.wait()
        if handle.is_cancel_requested:
            handle.canceled()
            result.error_string = "canceled"
        else:
            handle.succeed()
        return result


def main():
    rclpy.init()
    node = Driver()
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
