"""Input health on the wall clock: rate, age of the newest input, stamp-to-publish latency."""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np
from rclpy.clock import Clock, ClockType

from quad_ftc_ros.core.errors import EXIT_FAILED
from quad_ftc_ros.ros.nodes.base import QuadNode
from quad_ftc_ros.ros.nodes.parameters import declare


class InputHealth:
    """On the wall clock: input rate, age of the newest input and stamp-to-publish latency.

    Logged every ``health_period`` seconds (parameter; 0 = off, the lockstep default, where
    stamps are sim time and an age means nothing), and once more for the last window when the
    node stops, so that a run shorter than the period reports too.
    """

    def __init__(self, node: QuadNode, topic: str) -> None:
        self.node, self.topic = node, topic
        self.period = float(declare(node, 'health_period', 0.0, 'wall clock: seconds between '
                                    'health lines (input rate, age, latency); 0 = off [s]',
                                    low=0.0, read_only=True))
        self.window_start = time.monotonic()
        self.count = 0
        self.newest_stamp: int | None = None
        self.last_arrival: float | None = None    # time.monotonic() of the newest input
        self.latencies_ms: list[float] = []
        if self.period > 0.0:
            self.timer = node.create_timer(self.period, self.report,
                                           clock=Clock(clock_type=ClockType.STEADY_TIME))
            node.at_exit.append(self.report)

    def received(self, stamp_ns: int) -> None:
        """An input with this header stamp arrived."""
        self.count += 1
        self.newest_stamp = stamp_ns
        self.last_arrival = time.monotonic()

    def answered(self, stamp_ns: int) -> None:
        """An output for the input of this stamp is being published now."""
        if self.period > 0.0:
            self.latencies_ms.append((time.time_ns() - stamp_ns) / 1e6)

    def report(self) -> None:
        """One health line, then start a new window."""
        if self.newest_stamp is None:
            self.node.get_logger().warn(f'health: no input on {self.topic} yet')
            return
        age = (time.time_ns() - self.newest_stamp) / 1e6
        window = max(time.monotonic() - self.window_start, 1e-9)
        line = (f'health: {self.topic} {self.count / window:.1f} Hz, newest input '
                f'{age:.1f} ms old')
        if self.latencies_ms:
            line += (f', stamp-to-publish latency median {np.median(self.latencies_ms):.2f} ms, '
                     f'p99 {np.percentile(self.latencies_ms, 99):.2f} ms')
        self.node.get_logger().info(line)
        self.window_start = time.monotonic()
        self.count = 0
        self.latencies_ms = []




class StepPace:
    """On the wall clock, whether a hosted plug-in keeps up: over the last WINDOW steps it
    must take less processor time than the input time those steps covered, or its inputs back
    up behind it (the graph's reliable topics keep every message) until the nodes that feed it
    stall. Too slow, the node finishes with EXIT_FAILED and one line that says how slow (per
    control period of input). It counts the node's own processor time (``time.thread_time``),
    not the wall clock: a machine starved by other work is not the plug-in's fault; and a step
    that catches up on several periods of input after such a starved spell is given those
    periods (its stamp's advance over the previous step's), not one. In lockstep the graph
    waits for it by design, and nothing is checked."""

    WINDOW = 20

    def __init__(self, node: QuadNode, what: str, period_ns: int, *, wall_clock: bool) -> None:
        self.node, self.what, self.period_s = node, what, period_ns / 1e9
        self.period_ns = period_ns
        self.wall_clock = wall_clock
        self.times: list[tuple[float, float]] = []     # (processor time [s], periods covered)
        self.last_stamp: int | None = None

    def timed(self, step: Callable[[], Any], stamp_ns: int | None = None) -> Any:
        """``step()``, timed; ``stamp_ns``: the input time it brings the plug-in to. The node
        is finished once the window's processor time per period of input exceeds the period."""
        if not self.wall_clock:
            return step()
        start = time.thread_time()
        try:
            return step()
        finally:
            periods = 1.0
            if stamp_ns is not None:
                if self.last_stamp is not None:
                    periods = max(1.0, (stamp_ns - self.last_stamp) / self.period_ns)
                self.last_stamp = stamp_ns
            self.times = [*self.times[-(self.WINDOW - 1):],
                          (time.thread_time() - start, periods)]
            mean = sum(cpu for cpu, _ in self.times) / sum(n for _, n in self.times)
            if len(self.times) == self.WINDOW and mean > self.period_s:
                self.node.finish(EXIT_FAILED, f'{self.what} took {mean * 1e3:.3g} ms of '
                                 f'processor time per period of input, the period is '
                                 f'{self.period_s * 1e3:.3g} ms: it cannot keep up on the '
                                 'wall clock')
