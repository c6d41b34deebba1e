"""One rclpy node in its own context and executor, on a chosen ROS domain:
what every tool of this package runs on."""
from __future__ import annotations

import time


class Session:
    """``Session(name, domain)``: an rclpy context, node and single-threaded
    executor; ``close()`` ends all three. Fast DDS gets the project's
    large-data profile unless the user named one."""

    def __init__(self, name: str, domain: int | None = None, timeout: float = 10.0):
        from .qos import large_data_profile

        large_data_profile()
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.rclpy = rclpy
        self.timeout = timeout
        self.ctx = rclpy.Context()
        if domain is None:
            rclpy.init(context=self.ctx)
        else:
            rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)

    def spin_once(self, timeout: float = 0.05) -> None:
        self.ex.spin_once(timeout_sec=timeout)

    def spin_until(self, pred, timeout: float | None = None):
        """Spins until ``pred()`` is truthy or the timeout; its last value."""
        end = time.monotonic() + (self.timeout if timeout is None else timeout)
        v = pred()
        while not v and time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.05)
            v = pred()
        return v

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.ctx)
