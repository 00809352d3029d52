"""Parameter sweeps with the in-process loop: the Table I delay search and the fault envelope.

"Tracks" (the criterion of the envelope): over the whole run the state stays finite, x and y
end within 0.05 m of the reference and (where they step) settle in their 2 % band before the
run ends, the altitude never leaves the reference by more than 0.5 m, the yaw never by more
than 0.5 rad, and the tilt stays below 45 deg.

The delay search scores a run by the transient cost
J = ITAE_x + ITAE_y + ITAE_z + 100 * integral(roll^2 + pitch^2) dt   [m s^2 + rad^2 s],
with ITAE = integral(t |e| dt); a run that does not stay finite scores inf.
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Callable, Sequence, TypeVar

import numpy as np

from quad_ftc_ros.analysis.metrics import result_metrics
from quad_ftc_ros.campaign.spec import Campaign
from quad_ftc_ros.core.closed_loop import batch_key, Result, simulate, simulate_batch
from quad_ftc_ros.core.controllers.base import law_attribute
from quad_ftc_ros.core.controllers.registry import law_factory
from quad_ftc_ros.core.model import PITCH, ROLL, STATE_NAMES, X, Y, Z
from quad_ftc_ros.core.params import load_model_config, ModelConfig
from quad_ftc_ros.core.scenario import load_scenario, Scenario

FINAL_ERROR_LIMIT = 0.05      # [m]
ALTITUDE_LIMIT = 0.5          # [m]
YAW_LIMIT = 0.5               # [rad]
TILT_LIMIT_DEG = 45.0
TILT_WEIGHT = 100.0           # weight of integral(roll^2 + pitch^2) in the delay-search cost
ENVELOPE_STEP = 0.01          # spacing of the k grid of the fault envelope
# Vehicles per batch: by ~2000 numpy's per-call cost is amortised (bench_core.py), and the
# kept signals (at most TRACKS_SIGNALS, 160 bytes per vehicle and step) stay within ~1.3 GB
# per worker for 20 s runs at 200 Hz.
BATCH_SIZE = 2048
TRACKS_SIGNALS = ('state', 'effort', 'thrust_cmd')      # what result_tracks reads
COST_SIGNALS = ('state',)                               # what result_cost reads

T = TypeVar('T')


def result_tracks(result: Result) -> bool:
    """True when a run meets the tracking criterion of this module."""
    if not np.all(np.isfinite(result.state)):
        return False
    metrics = result_metrics(result)
    # An axis without a step (a hover) has no settling time to meet.
    horizontal = all(metrics.axes[a].final_error < FINAL_ERROR_LIMIT
                     and (metrics.axes[a].step == 0.0
                          or math.isfinite(metrics.axes[a].settling_time)) for a in ('x', 'y'))
    return (horizontal and metrics.axes['z'].max_deviation < ALTITUDE_LIMIT
            and metrics.axes['yaw'].max_deviation < YAW_LIMIT
            and metrics.max_tilt_deg < TILT_LIMIT_DEG)


def evaluate_many(measure: Callable[[Result], T], scenarios: Sequence[Scenario],
                  config: ModelConfig, *, signals: Sequence[str], workers: int | None = None,
                  label: str = 'sweep') -> list[T]:
    """``measure`` of the run of every scenario, in order, on the campaign engine: chunks of
    runs stepped together (``measure_runs``) on the Dask workers of this machine.

    Scenarios are split evenly over the workers in chunks of at most BATCH_SIZE; only
    ``signals``, those ``measure`` reads, are kept. ``workers=1`` runs the chunks here.
    """
    from quad_ftc_ros.campaign.engine import map_in_order

    workers = workers or os.cpu_count() or 1
    size = max(1, min(BATCH_SIZE, -(-len(scenarios) // workers)))
    chunks = [list(range(i, min(i + size, len(scenarios))))
              for i in range(0, len(scenarios), size)]
    tasks = [(measure, [scenarios[i] for i in chunk], config, tuple(signals))
             for chunk in chunks]
    values: list = [None] * len(scenarios)
    for chunk, measured in zip(chunks, map_in_order(_measure_task, tasks, workers=workers,
                                                    label=label,
                                                    sizes=[len(c) for c in chunks])):
        for index, value in zip(chunk, measured):
            values[index] = value
    return values


def _measure_task(task) -> list:
    measure, scenarios, config, signals = task
    return measure_runs(measure, scenarios, config, signals=signals)


def measure_runs(measure: Callable[[Result], T], scenarios: Sequence[Scenario],
                 config: ModelConfig, *, signals: Sequence[str]) -> list[T]:
    """``measure`` of every run, in order, in this process: scenarios of equal duration, rate
    and controller stepped together (``simulate_batch``); with the motor model on, or a law
    that does not run batches (a plug-in may not), one by one."""
    groups: dict[tuple, list[int]] = {}
    for index, scenario in enumerate(scenarios):
        groups.setdefault(batch_key(scenario), []).append(index)
    values: list = [None] * len(scenarios)
    for indices in groups.values():
        group = [scenarios[i] for i in indices]
        batchable = law_attribute(law_factory(group[0].controller.name), 'supports_batch')
        if config.rotor.enabled or not batchable:
            results = [_simulate_judged(scenario, config) for scenario in group]
        else:
            with np.errstate(all='ignore'):      # a diverging run is judged, not reported
                results = simulate_batch(group, config, signals=signals)
        for index, result in zip(indices, results):
            values[index] = measure(result)
    return values


def _simulate_judged(scenario: Scenario, config: ModelConfig) -> Result:
    """``simulate``, where a run whose state leaves the finite numbers (math on floats then
    raises) is given as a run that diverged at once: every signal nan."""
    try:
        with np.errstate(all='ignore'):
            return simulate(scenario, config)
    except (ArithmeticError, ValueError):
        steps = scenario.steps
        nan = np.full((steps, 12), np.nan)
        four = np.full((steps, 4), np.nan)
        return Result(scenario=scenario, config=config, stamps_ns=scenario.stamps_ns(),
                      state=nan, state_delayed=nan, effort=four, thrust_cmd=four,
                      thrust_applied=four, fault_k=four, telemetry={},
                      final_state=np.full(12, np.nan))


def fault_envelope(scenario: Scenario, *, ks: Sequence[float],
                   config: ModelConfig | None = None, rotors: Sequence[int] = (1, 2, 3, 4),
                   workers: int | None = None) -> dict[int, float]:
    """Smallest tracking k per rotor: walking ``ks`` down from healthy, the last k that tracks
    before the first that does not (nan if none does). A campaign: one loss-of-effectiveness
    fault (starting when the scenario's first does), its rotor and k on a grid."""
    config = load_model_config() if config is None else config
    ks = sorted((float(k) for k in ks), reverse=True)
    start = scenario.faults[0].start if scenario.faults else 0.0
    campaign = Campaign.of_scenario('fault envelope', scenario, fixed={'faults': [
        {'rotor': 1, 'k': 1.0, 'start': start, 'end': None}]},
        grid={'faults.0.rotor': list(rotors), 'faults.0.k': ks})
    cells = [(rotor, k) for rotor in rotors for k in ks]       # the campaign's run order
    flags = dict(zip(cells, evaluate_many(result_tracks, campaign.scenarios(), config,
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


def envelope_report(scenario_names: Sequence[str], *, step: float = ENVELOPE_STEP,
                    config: ModelConfig | None = None) -> str:
    """The fault envelope of each scenario against the physical bound, as text."""
    config = load_model_config() if config is None else config
    ks = k_grid(step)
    bound = physical_bound(config)
    lines = [f'physical bound: k >= (m g / 4) / F_max = {bound:.3f}',
             f'{"scenario":<20} ' + ' '.join(f'rotor {r:<4}' for r in (1, 2, 3, 4))]
    for name in scenario_names:
        envelope = fault_envelope(load_scenario(name), ks=ks, config=config)
        lines.append(f'{name:<20} ' + ' '.join(f'{envelope[r]:<10.2f}' for r in (1, 2, 3, 4)))
    return '\n'.join(lines)


def result_cost(result: Result) -> float:
    """J of one run (module docstring); inf when the state leaves the finite numbers."""
    # One gather of the columns J reads (a batch's results are strided views). A state that
    # leaves the finite numbers takes these columns with it within a step, hence the final
    # state's check covers the last step.
    x, y, z, roll, pitch = result.state[:, [X, Y, Z, ROLL, PITCH]].T
    t, reference = result.t, result.scenario.reference
    dt = float(t[1] - t[0])
    itae = np.sum(t * (np.abs(reference.x - x) + np.abs(reference.y - y)
                       + np.abs(reference.z - z)))
    tilt = np.sum(roll ** 2 + pitch ** 2)
    cost = float((itae + TILT_WEIGHT * tilt) * dt)
    finite = math.isfinite(cost) and bool(np.all(np.isfinite(result.final_state)))
    return cost if finite else math.inf


def transient_cost(scenario: Scenario, config: ModelConfig) -> float:
    """J of the run of one scenario."""
    return result_cost(simulate(scenario, config))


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
                 cost: Callable[[Result], float] = result_cost,
                 signals: Sequence[str] = COST_SIGNALS,
                 grids: dict[str, np.ndarray] | None = None,
                 workers: int | None = None) -> list[DelayCurve]:
    """Vary one state's delay at a time around the base scenario; one curve per state.

    ``cost`` scores a run; ``signals`` are those it reads."""
    config = load_model_config() if config is None else config
    period = 1.0 / scenario.control_rate
    base = {state: float(scenario.delays[STATE_NAMES.index(state)]) for state in states}
    grids = grids or {state: np.union1d(delay_grid(state, period), [base[state]])
                      for state in states}
    # One campaign per state (its delay on a grid), run together.
    cells = [(state, float(d)) for state in states for d in grids[state]]
    runs = [run for state in states for run in Campaign.of_scenario(
        f'delay search {state}', scenario,
        grid={f'delays.{state}': [float(d) for d in grids[state]]}).scenarios()]
    costs = dict(zip(cells, evaluate_many(cost, runs, config, signals=signals,
                                          workers=workers, label='delay search')))
    return [DelayCurve(state, np.array(grids[state], dtype=float),
                       np.array([costs[state, float(d)] for d in grids[state]]),
                       base[state])
            for state in states]


def uniform_delay_curve(scenario: Scenario, delays: Sequence[float], *,
                        config: ModelConfig | None = None) -> DelayCurve:
    """The cost of the same delay on every state: plain sensory latency, no DSF."""
    config = load_model_config() if config is None else config
    campaign = Campaign.of_scenario('uniform latency', scenario, grid={'delays': [
        {state: float(delay) for state in STATE_NAMES} for delay in delays]})
    costs = evaluate_many(result_cost, campaign.scenarios(), config, signals=COST_SIGNALS,
                          label='uniform latency')
    return DelayCurve('all states', np.array(delays, dtype=float), np.array(costs), 0.0)


def delay_search_table(curves: Sequence[DelayCurve]) -> list[list[str]]:
    """Rows: state, Table I delay, our optimum, J at 0, at Table I, at the optimum, shape."""
    rows = []
    for curve in curves:
        rows.append([curve.state, f'{curve.base_delay:g}', f'{curve.optimum:g}',
                     f'{curve.costs[0]:.2f}', f'{curve.cost_at(curve.base_delay):.2f}',
                     f'{curve.costs.min():.2f}', curve.shape])
    return rows


DELAY_TABLE_HEADER = ['state', 'Table I [s]', 'search optimum [s]', 'J at 0', 'J at Table I',
                      'J at optimum', 'shape of J(tau)']
