"""Parameter sweeps as campaigns on the executor: the Table I delay search (each run scored by
its transient cost J) and the fault envelope (the smallest k that still tracks); both verdicts
are ``evaluation.criteria``'s."""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Sequence

import numpy as np

from quad_ftc_ros.campaigns.spec import Campaign
from quad_ftc_ros.core.closed_loop import Result
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.scenario import Scenario
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.evaluation.criteria import COST_SIGNALS, tracks, TRACKS_SIGNALS, transient_cost
from quad_ftc_ros.evaluation.executor import evaluate_runs

ENVELOPE_STEP = 0.01          # spacing of the k grid of the fault envelope


def fault_envelope(scenario: Scenario, *, ks: Sequence[float],
                   config: ModelConfig | None = None, rotors: Sequence[int] = (1, 2, 3, 4),
                   workers: int | None = None) -> dict[int, float]:
    """Smallest tracking k per rotor: walking ``ks`` down from healthy, the last k that tracks
    before the first that does not (nan if none does). A campaign: one loss-of-effectiveness
    fault (starting when the scenario's first does), its rotor and k on a grid."""
    config = scenario.model_config() if config is None else config
    ks = sorted((float(k) for k in ks), reverse=True)
    start = scenario.faults[0].start if scenario.faults else 0.0
    campaign = Campaign.of_scenario('fault envelope', scenario, fixed={'faults': [
        {'rotor': 1, 'k': 1.0, 'start': start, 'end': None}]},
        grid={'faults.0.rotor': list(rotors), 'faults.0.k': ks})
    cells = [(rotor, k) for rotor in rotors for k in ks]       # the campaign's run order
    flags = dict(zip(cells, evaluate_runs(tracks, campaign.scenarios(), config,
                                          signals=TRACKS_SIGNALS, workers=workers,
                                          label='fault envelope')))
    envelope = {}
    for rotor in rotors:
        envelope[rotor] = math.nan
        for k in ks:
            if not flags[rotor, k]:
                break
            envelope[rotor] = k
    return envelope


def physical_bound(config: ModelConfig) -> float:
    """The smallest k with which a weak rotor can still give hover thrust: (m g / 4) / F_max."""
    return config.vehicle.hover_thrust / config.vehicle.max_thrust


def k_grid(step: float = ENVELOPE_STEP) -> np.ndarray:
    """The effectiveness values of the fault envelope: 1 down to 0 in ``step``."""
    return np.round(np.arange(1.0, -step / 2, -step), 6)


@dataclasses.dataclass(frozen=True)
class DelayCurve:
    """The cost of one state's delay over a grid, the others held at the base scenario's."""

    state: str
    delays: np.ndarray
    costs: np.ndarray
    base_delay: float        # the base scenario's delay of this state (Table I)

    @property
    def optimum(self) -> float:
        """The grid delay of least cost (the smallest such, on ties)."""
        return float(self.delays[int(np.argmin(self.costs))])

    def cost_at(self, delay: float) -> float:
        """The cost at a grid delay."""
        return float(self.costs[int(np.argmin(np.abs(self.delays - delay)))])

    @property
    def shape(self) -> str:
        """'improves, then deteriorates' when the optimum is inside the grid and both ends cost
        more; else which way the cost only goes."""
        best = int(np.argmin(self.costs))
        if 0 < best < len(self.costs) - 1:
            return 'improves, then deteriorates'
        if best == 0:
            return 'deteriorates from zero' if self.costs[-1] > self.costs[0] else 'flat'
        return 'improves to the end of the grid'


def delay_grid(state: str, period: float) -> np.ndarray:
    """The delays tried for one state: whole control periods up to about twice Table I."""
    span = {'x': 0.6, 'y': 0.8, 'z': 0.3, 'roll': 0.12, 'pitch': 0.12, 'yaw': 0.05}.get(
        state, 0.1)
    count = int(round(span / period))
    step = max(1, count // 24)
    return np.arange(0, count + 1, step) * period


def delay_search(scenario: Scenario, *, states: Sequence[str] = STATE_NAMES,
                 config: ModelConfig | None = None,
                 cost: Callable[[Result], float] = transient_cost,
                 signals: Sequence[str] = COST_SIGNALS,
                 grids: dict[str, np.ndarray] | None = None,
                 workers: int | None = None) -> list[DelayCurve]:
    """Vary one state's delay at a time around the base scenario; one curve per state.

    ``cost`` scores a run; ``signals`` are those it reads."""
    config = scenario.model_config() if config is None else config
    period = 1.0 / scenario.control_rate
    base = {state: float(scenario.delays[STATE_NAMES.index(state)]) for state in states}
    grids = grids or {state: np.union1d(delay_grid(state, period), [base[state]])
                      for state in states}
    # One campaign per state (its delay on a grid), run together.
    cells = [(state, float(d)) for state in states for d in grids[state]]
    runs = [run for state in states for run in Campaign.of_scenario(
        f'delay search {state}', scenario,
        grid={f'delays.{state}': [float(d) for d in grids[state]]}).scenarios()]
    costs = dict(zip(cells, evaluate_runs(cost, runs, config, signals=signals,
                                          workers=workers, label='delay search')))
    return [DelayCurve(state, np.array(grids[state], dtype=float),
                       np.array([costs[state, float(d)] for d in grids[state]]),
                       base[state])
            for state in states]


def uniform_delay_curve(scenario: Scenario, delays: Sequence[float], *,
                        config: ModelConfig | None = None) -> DelayCurve:
    """The cost of the same delay on every state: plain sensory latency, no DSF."""
    config = scenario.model_config() if config is None else config
    campaign = Campaign.of_scenario('uniform latency', scenario, grid={'delays': [
        {state: float(delay) for state in STATE_NAMES} for delay in delays]})
    costs = evaluate_runs(transient_cost, campaign.scenarios(), config, signals=COST_SIGNALS,
                          label='uniform latency')
    return DelayCurve('all states', np.array(delays, dtype=float), np.array(costs), 0.0)
