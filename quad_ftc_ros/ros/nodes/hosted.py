"""What the two estimator nodes share: stepping a hosted estimator (fault or state) whose
failure holds its last good estimate, saying that failure once, and the cadence of their
/diagnostics statuses."""

from __future__ import annotations

from typing import Any

import numpy as np

from quad_ftc_ros.core.errors import PluginError
from quad_ftc_ros.core.timebase import NS_PER_S
from quad_ftc_ros.ros.nodes.base import QuadNode

DIAGNOSTICS_PERIOD_NS = NS_PER_S     # a status is said again every 1 s of stamp time


class Cadence:
    """When a status goes out on /diagnostics: at the first, at each change of what it says,
    and again every DIAGNOSTICS_PERIOD_NS of stamp time."""

    def __init__(self) -> None:
        self.value: tuple | None = None     # what was said last, as a tuple
        self.stamp: int | None = None       # ... at this stamp

    def due(self, value, stamp: int) -> tuple[bool, bool]:
        """(whether to say ``value`` now, whether it changes what was said before); the
        caller that says it calls ``said``. ``value``: a sequence (decisions, warning names)."""
        first = self.stamp is None
        changed = not first and self.value != tuple(np.asarray(value).tolist())
        return first or changed or stamp - self.stamp >= DIAGNOSTICS_PERIOD_NS, changed

    def said(self, value, stamp: int) -> None:
        self.value, self.stamp = tuple(np.asarray(value).tolist()), stamp


class HostedEstimatorNode(QuadNode):
    """A node that steps a hosted estimator (``host``: an EstimatorHost or a
    StateEstimatorHost) under its processing-time guard (``pace``) and counts its answers
    (``health``); the subclass sets those three and ``diagnostics_pub``."""

    failure_error: type[PluginError]     # what the host raises for a failed estimator
    failure_names: tuple[str, str]       # (what, parameter) the failure is said with

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.failure: PluginError | None = None

    def step_host(self, stamp: int, *inputs):
        """The estimate of ``stamp``: the estimator's, or its last good one once it failed."""
        if self.failure is None:
            try:
                self.pace.timed(lambda: self.host.step(stamp, *inputs), stamp)
            except self.failure_error as exc:
                self.fail(exc)
        self.health.answered(stamp)
        return self.host.last

    def fail(self, exc: PluginError) -> None:
        """The estimator failed: say so once; its last good estimate holds from now on."""
        self.failure = exc
        self.say_failure(exc, *self.failure_names, 'its last good estimate holds from now on')
