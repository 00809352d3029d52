"""Estimators side by side: the same scenarios flown with each fault estimator, or with each
state estimator, in process, with the figures of each run and each estimator's cost per step.

The cost is timed here, one estimator's scenarios after another's in this process (no
workers), and stated beside a baseline flown the same way: the oracle for fault estimators
(it estimates nothing), the true state for state estimators (the scenarios without their
state estimator). Machines differ, so the ratio to the baseline is the figure to compare.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from typing import Sequence

import numpy as np

from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.estimators.registry import ORACLE
from quad_ftc_ros.core.scenario import load_scenario, PAPER_SCENARIOS, Scenario
from quad_ftc_ros.evaluation.executor import evaluate_in_process
from quad_ftc_ros.evaluation.fdi import FDI_SIGNALS, FdiMetrics, result_fdi_metrics
from quad_ftc_ros.evaluation.state_estimation import (
    angle_wrapped,
    result_state_estimation_metrics,
    StateEstimationMetrics,
)

FAULT_SCENARIOS = PAPER_SCENARIOS
STATE_SCENARIOS = ('hover_fault_suite',)      # a state estimator needs the sensor suite
TRUE_STATE = 'true state'                     # the state estimators' baseline


@dataclasses.dataclass(frozen=True)
class EstimatorRun:
    """One scenario flown with one estimator."""

    estimator: str
    scenario: str
    fdi: FdiMetrics | None                      # None: no fault estimator ran
    state: StateEstimationMetrics | None        # None: no state estimator ran
    failures: tuple[str, ...]                   # the plug-ins' failures in the run
    t: np.ndarray                               # (N,) [s] of the traces below
    k_hat: np.ndarray | None                    # (N, 4) the fault estimate, per rotor
    k_true: np.ndarray                          # (N, 4) the injector's effectiveness
    error: np.ndarray | None                    # (N, 12) state estimate - true state, SI


@dataclasses.dataclass(frozen=True)
class Cost:
    """What one estimator's scenarios cost, flown one after another in this process."""

    estimator: str
    steps: int
    seconds: float

    @property
    def per_step(self) -> float:
        """[s] of wall time per control step, the whole loop's."""
        return self.seconds / self.steps


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Every (estimator, scenario) run, estimator by estimator, and the costs with the
    baseline's first."""

    runs: list[EstimatorRun]
    costs: list[Cost]

    @property
    def baseline(self) -> Cost:
        return self.costs[0]


def _evaluate(label: str, result) -> EstimatorRun:
    error = (None if result.state_estimate is None
             else angle_wrapped(result.state_estimate - result.state))
    return EstimatorRun(label, result.scenario.name, result_fdi_metrics(result),
                        result_state_estimation_metrics(result), tuple(result.failures),
                        result.t, result.fault_estimate, result.fault_k, error)


def _fly(scenarios: list[Scenario], label: str) -> tuple[list[EstimatorRun], Cost]:
    began = time.perf_counter()
    runs = evaluate_in_process(functools.partial(_evaluate, label), scenarios, None,
                               signals=(*FDI_SIGNALS, 'state'))
    seconds = time.perf_counter() - began
    return runs, Cost(label, sum(s.steps for s in scenarios), seconds)


def compare_fault_estimators(names: Sequence[str], scenario_names: Sequence[str] = FAULT_SCENARIOS
                             ) -> Comparison:
    """Each scenario flown with each fault estimator (the scenario's law and everything else
    kept), and the oracle's flights for the cost baseline; the oracle itself is refused (it
    estimates nothing: it is the baseline)."""
    if ORACLE in names:
        raise QuadFtcError(f'--estimators {ORACLE}: the oracle estimates nothing (it is the cost '
                           'baseline); give estimators (mm, ekf or a plug-in)')
    runs, costs = [], []
    for name in (ORACLE, *names):
        flown, cost = _fly([load_scenario(s, estimator=name) for s in scenario_names], name)
        costs.append(cost)
        if name != ORACLE:
            runs.extend(flown)
    return Comparison(runs, costs)


def compare_state_estimators(names: Sequence[str],
                             scenario_names: Sequence[str] = STATE_SCENARIOS) -> Comparison:
    """Each scenario flown with each state estimator, and flown on the true state (its
    state estimator removed, its sensor suite still simulated) for the cost baseline."""
    costs = []
    truth = [dataclasses.replace(load_scenario(s), state_estimator=None) for s in scenario_names]
    _, cost = _fly(truth, TRUE_STATE)
    costs.append(cost)
    runs = []
    for name in names:
        flown, cost = _fly([load_scenario(s, state_estimator=name) for s in scenario_names],
                           name)
        costs.append(cost)
        runs.extend(flown)
    return Comparison(runs, costs)
