"""Parameter sweeps with the in-process loop: the single-rotor fault envelope.

"Tracks" (the criterion of the envelope): over the whole run the state stays finite, x and y
end within 0.05 m of the reference and settle in their 2 % band before the run ends, the
altitude never leaves the reference by more than 0.5 m and the tilt stays below 45 deg.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
import dataclasses
import math
import os
from typing import Sequence

import numpy as np

from quad_ftc_ros.analysis.metrics import result_metrics
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.core.params import load_model_config, ModelConfig
from quad_ftc_ros.core.scenario import load_scenario, Scenario

FINAL_ERROR_LIMIT = 0.05      # [m]
ALTITUDE_LIMIT = 0.5          # [m]
TILT_LIMIT_DEG = 45.0


def tracks(scenario: Scenario, config: ModelConfig) -> bool:
    """True when the run meets the tracking criterion of this module."""
    result = simulate(scenario, config)
    if not np.all(np.isfinite(result.state)):
        return False
    metrics = result_metrics(result)
    horizontal = all(metrics.axes[a].final_error < FINAL_ERROR_LIMIT
                     and math.isfinite(metrics.axes[a].settling_time) for a in ('x', 'y'))
    return (horizontal and metrics.axes['z'].max_deviation < ALTITUDE_LIMIT
            and metrics.max_tilt_deg < TILT_LIMIT_DEG)


def with_single_fault(scenario: Scenario, rotor: int, k: float) -> Scenario:
    """The scenario with its faults replaced by one on ``rotor`` at effectiveness ``k``.

    The fault starts when the scenario's first fault starts (t = 0 if it has none).
    """
    start = scenario.faults[0].start if scenario.faults else 0.0
    return dataclasses.replace(scenario, faults=(Fault(rotor=rotor, k=k, start=start),))


def smallest_tracking_k(scenario: Scenario, rotor: int, ks: Sequence[float],
                        config: ModelConfig) -> float:
    """Walk ``ks`` downwards from healthy; return the last k that tracks (nan if none does)."""
    last = math.nan
    for k in sorted(ks, reverse=True):
        if not tracks(with_single_fault(scenario, rotor, k), config):
            break
        last = k
    return last


def _envelope_cell(args) -> tuple[int, float]:
    scenario, rotor, ks, config = args
    return rotor, smallest_tracking_k(scenario, rotor, ks, config)


def fault_envelope(scenario: Scenario, *, ks: Sequence[float],
                   config: ModelConfig | None = None, rotors: Sequence[int] = (1, 2, 3, 4),
                   workers: int | None = None) -> dict[int, float]:
    """Smallest tracking k per rotor, rotors in parallel processes."""
    config = load_model_config() if config is None else config
    cells = [(scenario, rotor, list(ks), config) for rotor in rotors]
    workers = workers or min(len(cells), os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return dict(pool.map(_envelope_cell, cells))


def physical_bound(config: ModelConfig) -> float:
    """The smallest k with which a weak rotor can still give hover thrust: (m g / 4) / F_max."""
    return config.vehicle.hover_thrust / config.vehicle.max_thrust


def envelope_report(scenario_names: Sequence[str], *, step: float = 0.01,
                    config: ModelConfig | None = None) -> str:
    """The fault envelope of each scenario against the physical bound, as text."""
    config = load_model_config() if config is None else config
    ks = np.round(np.arange(1.0, -step / 2, -step), 6)
    bound = physical_bound(config)
    lines = [f'physical bound: k >= (m g / 4) / F_max = {bound:.3f}',
             f'{"scenario":<20} ' + ' '.join(f'rotor {r:<4}' for r in (1, 2, 3, 4))]
    for name in scenario_names:
        envelope = fault_envelope(load_scenario(name), ks=ks, config=config)
        lines.append(f'{name:<20} ' + ' '.join(f'{envelope[r]:<10.2f}' for r in (1, 2, 3, 4)))
    return '\n'.join(lines)
