"""Control laws side by side: the paper's scenarios flown by each law, the transient of a fault
at hover, and the fault envelope per law, all with the in-process loop (the graph gives the
same numbers, tested). The figures are those of ``evaluation``; the tables are the reports'.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

from quad_ftc_ros.campaigns.sweeps import fault_envelope, k_grid
from quad_ftc_ros.core.closed_loop import Result
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.scenario import load_scenario, PAPER_SCENARIOS, Scenario
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.evaluation.criteria import tracks, TRACKS_SIGNALS, transient_cost
from quad_ftc_ros.evaluation.executor import evaluate_runs
from quad_ftc_ros.evaluation.fdi import FDI_SIGNALS
from quad_ftc_ros.evaluation.metrics import (
    attitude_peak,
    recovery_time,
    result_metrics,
    RunMetrics,
)

LAWS = ('ftsmc', 'lqr', 'aftsmc')
SCENARIOS = (*PAPER_SCENARIOS, 'hover_fault')    # what compare --laws flies by default
HOVER_FAULT = 'hover_fault'
ENVELOPE_SCENARIO = 'paper_fig4_ftsmc'


@dataclasses.dataclass(frozen=True)
class LawRun:
    """One scenario flown by one law, with its figures."""

    law: str
    scenario: str
    result: Result
    metrics: RunMetrics
    cost: float                 # J (evaluation.criteria)
    tracks: bool                # the tracking criterion (evaluation.criteria)
    attitude_peak_deg: float    # max |roll|, |pitch| after the first fault [deg], nan if none
    recovery_time: float        # [s] (evaluation.metrics), nan without a fault


def flown_by(scenario: Scenario, law: str) -> Scenario:
    """The scenario with its law replaced by ``law`` (that law's default parameters)."""
    return scenario.with_controller(parse_controller(law, f'law {law}'))


def _law_run(result: Result) -> LawRun:
    metrics = result_metrics(result)
    return LawRun(result.scenario.controller.name, result.scenario.name, result, metrics,
                  transient_cost(result), tracks(result, metrics), attitude_peak(result),
                  recovery_time(result))


def fly_laws(laws: Sequence[str], scenario_names: Sequence[str],
                 config: ModelConfig | None = None) -> list[LawRun]:
    """Every scenario flown by every law, law by law."""
    scenarios = [flown_by(load_scenario(name), law) for law in laws for name in scenario_names]
    return fly(scenarios, config)


def fly(scenarios: Sequence[Scenario], config: ModelConfig | None = None) -> list[LawRun]:
    """Each scenario flown by its own law, with the figures of each run, in order (each result
    with the signals of its figures and of its fault estimation)."""
    return evaluate_runs(_law_run, scenarios, config, signals=TRACKS_SIGNALS + FDI_SIGNALS,
                         label='laws')


def envelopes_by_law(laws: Sequence[str], *, scenario: str = ENVELOPE_SCENARIO,
                     ks: Sequence[float] | None = None,
                     config: ModelConfig | None = None) -> dict[str, dict[int, float]]:
    """The smallest tracking k per rotor of each law, on ``scenario``'s step and fault time."""
    base = load_scenario(scenario)
    ks = k_grid() if ks is None else ks
    return {law: fault_envelope(flown_by(base, law), ks=ks, config=config) for law in laws}
