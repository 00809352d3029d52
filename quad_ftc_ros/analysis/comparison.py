"""Control laws side by side: the paper's scenarios flown by each law, the transient of a fault
at hover, and the fault envelope per law, all with the in-process loop (the graph gives the
same numbers, tested).

Recovery time: from the fault's start until the altitude is back, for good, within
RECOVERY_BAND of the reference and x, y within RECOVERY_BAND too (0 if it never left).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from quad_ftc_ros.analysis.metrics import result_metrics, RunMetrics
from quad_ftc_ros.analysis.sweeps import (evaluate_many, fault_envelope, k_grid, result_cost,
                                          result_tracks)
from quad_ftc_ros.core.closed_loop import Result
from quad_ftc_ros.core.controllers.registry import parse_controller
from quad_ftc_ros.core.model import PITCH, ROLL, X, Y, Z
from quad_ftc_ros.core.params import load_model_config, ModelConfig
from quad_ftc_ros.core.scenario import load_scenario, Scenario

LAWS = ('ftsmc', 'lqr', 'aftsmc')
RECOVERY_BAND = 0.01          # [m]
HOVER_FAULT = 'hover_fault'
ENVELOPE_SCENARIO = 'paper_fig4_ftsmc'


@dataclasses.dataclass(frozen=True)
class LawRun:
    """One scenario flown by one law, with its figures."""

    law: str
    scenario: str
    result: Result
    metrics: RunMetrics
    cost: float                 # J of the delay search
    tracks: bool                # the fault envelope's criterion
    attitude_peak_deg: float    # max |roll|, |pitch| after the first fault [deg], nan if none
    recovery_time: float        # [s] (module docstring), nan without a fault


def flown_by(scenario: Scenario, law: str) -> Scenario:
    """The scenario with its law replaced by ``law`` (that law's default parameters)."""
    return scenario.with_controller(parse_controller(law, f'law {law}'))


def _fault_onset(scenario: Scenario) -> float | None:
    """When the first fault starts [s], None without a fault."""
    return min((f.start for f in scenario.faults), default=None)


def recovery_time(result: Result, band: float = RECOVERY_BAND) -> float:
    """Seconds from the first fault's start until x, y, z stay within ``band`` of the
    reference (inf if they never do, nan without a fault)."""
    onset = _fault_onset(result.scenario)
    if onset is None:
        return math.nan
    reference = result.scenario.reference
    error = np.abs(result.state[:, [X, Y, Z]] - [reference.x, reference.y, reference.z])
    outside = np.nonzero(np.any(error > band, axis=1) & (result.t >= onset))[0]
    if len(outside) == 0:
        return 0.0
    if outside[-1] == len(result.t) - 1 or not np.all(np.isfinite(result.state)):
        return math.inf
    return float(result.t[outside[-1] + 1] - onset)


def attitude_peak(result: Result) -> float:
    """max |roll|, |pitch| after the first fault starts [deg] (nan without a fault)."""
    onset = _fault_onset(result.scenario)
    if onset is None:
        return math.nan
    after = result.t >= onset
    return float(np.degrees(np.abs(result.state[after][:, [ROLL, PITCH]]).max()))


def _law_run(result: Result) -> LawRun:
    return LawRun(result.scenario.controller.name, result.scenario.name, result,
                  result_metrics(result), result_cost(result), result_tracks(result),
                  attitude_peak(result), recovery_time(result))


def compare_laws(laws: Sequence[str], scenario_names: Sequence[str],
                 config: ModelConfig | None = None) -> list[LawRun]:
    """Every scenario flown by every law, law by law."""
    config = load_model_config() if config is None else config
    scenarios = [flown_by(load_scenario(name), law) for law in laws for name in scenario_names]
    return evaluate_many(_law_run, scenarios, config, signals=('state', 'effort', 'thrust_cmd'),
                         label='laws')


def envelopes_by_law(laws: Sequence[str], *, scenario: str = ENVELOPE_SCENARIO,
                     ks: Sequence[float] | None = None,
                     config: ModelConfig | None = None) -> dict[str, dict[int, float]]:
    """The smallest tracking k per rotor of each law, on ``scenario``'s step and fault time."""
    base = load_scenario(scenario)
    ks = k_grid() if ks is None else ks
    return {law: fault_envelope(flown_by(base, law), ks=ks, config=config) for law in laws}


COMPARISON_HEADER = ['law', 'scenario', 'settling 2 % x / y [s]', 'overshoot x / y [%]',
                     'altitude dip [m]', 'attitude peak after the fault [deg]',
                     'recovery (1 cm) [s]', 'J', 'tracks']


def comparison_rows(runs: Sequence[LawRun]) -> list[list[str]]:
    """One table row per run."""
    rows = []
    for run in runs:
        x, y, z = (run.metrics.axes[a] for a in ('x', 'y', 'z'))
        settle = (f'{x.settling_time:.2f} / {y.settling_time:.2f}'
                  if x.step != 0.0 else '-')
        overshoot = f'{x.overshoot:.2f} / {y.overshoot:.2f}' if x.step != 0.0 else '-'
        rows.append([f'`{run.law}`', f'`{run.scenario}`', settle, overshoot,
                     f'{z.max_deviation:.3f}', f'{run.attitude_peak_deg:.2f}',
                     f'{run.recovery_time:.2f}', f'{run.cost:.2f}',
                     'yes' if run.tracks else 'no'])
    return rows


def envelope_rows(envelopes: dict[str, dict[int, float]], bound: float) -> list[list[str]]:
    """One row per law: smallest tracking k of rotors 1-4 and the physical bound."""
    return [[f'`{law}`', *(f'{env[r]:.2f}' for r in (1, 2, 3, 4)), f'{bound:.3f}']
            for law, env in envelopes.items()]


def format_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Aligned plain-text columns for a terminal."""
    cells = [list(header)] + [[c.strip('`') for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    return '\n'.join('  '.join(c.ljust(w) for c, w in zip(row, widths)) for row in cells)
