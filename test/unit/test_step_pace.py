"""The wall-clock pace check of a hosted plug-in (ros.nodes.health.StepPace): processor time
against the input time the steps covered."""

from __future__ import annotations

import time

from quad_ftc_ros.core.errors import EXIT_FAILED
from quad_ftc_ros.ros.nodes.health import StepPace

PERIOD_NS = 5_000_000


class Finishing:
    """What StepPace asks of its node: ``finish(status, line)``."""

    def __init__(self) -> None:
        self.finished: list[tuple[int, str]] = []

    def finish(self, status: int, line: str) -> None:
        self.finished.append((status, line))


def busy(seconds: float) -> None:
    """Spend ``seconds`` of this thread's processor time."""
    end = time.thread_time() + seconds
    while time.thread_time() < end:
        pass


def run(pace: StepPace, cost: float, advance: int, steps: int = StepPace.WINDOW) -> None:
    for k in range(steps):
        pace.timed(lambda: busy(cost), k * advance * PERIOD_NS)


def test_steps_slower_than_the_period_finish_the_node_with_one_line():
    node = Finishing()
    run(StepPace(node, "estimator 'x'", PERIOD_NS, wall_clock=True), 0.008, advance=1)
    assert len(node.finished) == 1 and node.finished[0][0] == EXIT_FAILED
    assert "estimator 'x' took 8" in node.finished[0][1]
    assert 'per period of input, the period is 5 ms' in node.finished[0][1]


def test_a_step_that_catches_up_on_several_periods_is_given_them():
    """8 ms of processor time for every 3 periods of input it brings (after a starved spell):
    2.7 ms a period, it keeps up."""
    node = Finishing()
    run(StepPace(node, "estimator 'x'", PERIOD_NS, wall_clock=True), 0.008, advance=3)
    assert node.finished == []


def test_fast_steps_and_lockstep_are_never_finished():
    node = Finishing()
    run(StepPace(node, "estimator 'x'", PERIOD_NS, wall_clock=True), 0.001, advance=1)
    run(StepPace(node, "estimator 'x'", PERIOD_NS, wall_clock=False), 0.008, advance=1)
    assert node.finished == []
