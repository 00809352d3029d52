"""The base class of every node of the graph: topics by role, rejected inputs, finishing."""

from __future__ import annotations

import time
from typing import Any, Callable

from rclpy.duration import Duration
from rclpy.node import Node

from quad_ftc_ros.core.errors import EXIT_OK, PluginError
from quad_ftc_ros.ros.conversions import (
    failure_diagnostics,
    MessageError,
    ns_from_time,
    odometry_and_state_from_cdr,
)
from quad_ftc_ros.ros.nodes.parameters import declare
from quad_ftc_ros.ros.qos import qos_profile
from quad_ftc_ros.ros.topics import DEFAULT_MAP, load_topic_map


class QuadNode(Node):
    """A node of the graph: topics by role from its topic map; it may ``finish`` on its own."""

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.exit_status: int | None = None
        self.on_finish: Callable[[], None] = lambda: None   # set by spin_nodes
        self.at_exit: list[Callable[[], None]] = []         # run by spin_nodes before flushing
        self.rejected = 0      # input messages refused as unusable
        self.topic_map = load_topic_map(declare(
            self, 'topic_map', DEFAULT_MAP, 'topic map: a bundled name (sim, mocap) or the path '
            'of a YAML file giving each role its topic, type and QoS', read_only=True))

    def convert(self, convert: Callable[[Any], Any], msg: Any, topic: str) -> Any | None:
        """``convert(msg)``, or None after a throttled warning naming topic and field."""
        try:
            return convert(msg)
        except MessageError as exc:
            self.rejected += 1
            self.get_logger().warn(f'{topic} rejected: {exc}', throttle_duration_sec=1.0)
            return None

    def odometry(self, data: bytes, topic: str) -> tuple[Any, Any, int] | None:
        """(message, 12-state vector, stamp [ns]) of a raw subscription's Odometry bytes, or
        None after ``convert``'s warning."""
        decoded = self.convert(odometry_and_state_from_cdr, data, topic)
        if decoded is None:
            return None
        msg, state = decoded
        return msg, state, ns_from_time(msg.header.stamp)

    def publisher(self, role: str, msg_type: Any):
        """A publisher on the topic, with the QoS, that the map gives ``role``."""
        spec = self.topic_map[role]
        return self.create_publisher(msg_type, spec.name, qos_profile(spec.qos))

    def subscription(self, role: str, msg_type: Any, callback: Callable[[Any], None], **kwargs):
        """A subscription on the topic, with the QoS, that the map gives ``role``."""
        spec = self.topic_map[role]
        return self.create_subscription(msg_type, spec.name, callback, qos_profile(spec.qos),
                                        **kwargs)

    def say_failure(self, exc: PluginError, what: str, key: str, then: str) -> None:
        """A hosted plug-in failed: log it once (``then``: what the node does from now on) and
        say it on /diagnostics (``diagnostics_pub``), where the recorder finds it."""
        self.get_logger().error(f'{exc}; {then}')
        self.diagnostics_pub.publish(failure_diagnostics(
            self.get_name(), what, exc.failure, exc.stamp_ns,
            {key: exc.name, 'stamp_ns': str(exc.stamp_ns)}))

    def finish(self, status: int, message: str) -> None:
        """Ask the main loop to stop with ``status``; ``message`` is logged once."""
        if self.exit_status is None:
            log = self.get_logger().info if status == EXIT_OK else self.get_logger().error
            log(message)
            self.exit_status = status
            self.on_finish()

    def flush(self, timeout: float = 2.0) -> None:
        """Wait (``timeout`` in all) until every reliable message published is acknowledged.

        A reader whose process was killed stays matched until its lease ends and never
        acknowledges, hence one deadline for all publishers.
        """
        deadline = time.monotonic() + timeout
        for publisher in self.publishers:
            left = deadline - time.monotonic()
            if left <= 0.0 or not publisher.wait_for_all_acked(Duration(seconds=left)):
                break


