"""The readiness gate: a node acts only once the nodes it feeds are listening."""

from __future__ import annotations

from typing import Any, Callable

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from quad_ftc_ros.ros.nodes.parameters import declare


class OutputGate:
    """Holds a node's work until each of its publishers has its expected subscribers.

    In lockstep a message published before its readers are matched is lost and the loop
    stalls, so a node acts only once the ones it feeds are listening. The expected counts come
    from ``min_subscribers.<output>`` parameters (0: do not wait, the default when run alone).
    """

    def __init__(self, node: Node, publishers: dict[str, Any]) -> None:
        self.node = node
        self.required = {
            name: (publisher, declare(node, f'min_subscribers.{name}', 0,
                                      f'subscribers the {name} output waits for before the node '
                                      'acts (0: none; set by the entry script)', low=0,
                                      read_only=True))
            for name, publisher in publishers.items()}
        self.open = False
        self.pending: list[tuple[Callable[[Any], None], Any]] = []
        # A steady clock: with use_sim_time, sim time stands still until the loop runs.
        self.timer = node.create_timer(0.01, self._drain,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def is_open(self) -> bool:
        """True once every output has its subscribers (and from then on)."""
        if not self.open:
            self.open = all(publisher.get_subscription_count() >= count
                            for publisher, count in self.required.values())
            if self.open:
                self.timer.cancel()
        return self.open

    def submit(self, handler: Callable[[Any], None], msg: Any) -> None:
        """Run ``handler(msg)`` now if open, else once the gate opens, in arrival order."""
        if self.pending or not self.is_open():
            self.pending.append((handler, msg))
            self._drain()
            return
        handler(msg)

    def _drain(self) -> None:
        if not self.pending or not self.is_open():
            return
        pending, self.pending = self.pending, []
        for handler, msg in pending:
            handler(msg)


