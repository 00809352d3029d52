"""Real-time factor of the in-process loop (`simulate`) and how its cost scales with duration.

Run: python benchmarks/bench_core.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

import dataclasses
import time

from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.params import load_model_config
from quad_ftc_ros.core.scenario import load_scenario

REPEATS = 3


def wall_time(scenario, config) -> float:
    """Best of REPEATS wall times of one run [s]."""
    best = float('inf')
    for _ in range(REPEATS):
        start = time.perf_counter()
        simulate(scenario, config)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    config = load_model_config()
    scenario = load_scenario('paper_fig4_dsf')
    rk4_rate = scenario.control_rate * config.substeps
    print(f'paper_fig4_dsf: control {scenario.control_rate:g} Hz, RK4 {rk4_rate:g} Hz '
          f'({config.substeps} substeps), best of {REPEATS}')
    print(f'{"simulated [s]":>14} {"wall [s]":>10} {"real-time factor":>17} {"us per step":>12}')
    for duration in (5.0, 10.0, 20.0, 40.0, 80.0):
        run = dataclasses.replace(scenario, duration=duration)
        wall = wall_time(run, config)
        print(f'{duration:>14.0f} {wall:>10.3f} {duration / wall:>17.1f} '
              f'{wall / run.steps * 1e6:>12.1f}')


if __name__ == '__main__':
    main()
