"""Speed of the in-process loop: one run (`simulate`) and batches (`simulate_batch`, sweeps).

Run: python benchmarks/bench_core.py   (prints figures; asserts nothing)

1. one run of paper_fig4_dsf: real-time factor and its scaling with duration;
2. one batch in this process: simulated seconds per wall second by batch size;
3. a sweep as `quad-ftc sweep` runs it (evaluate_runs: batches in every core, the cost J of
   each run): simulated seconds per wall second in total.
"""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np

from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.criteria import COST_SIGNALS, TRACKS_SIGNALS, transient_cost
from quad_ftc_ros.evaluation.executor import evaluate_runs, MAX_CHUNK

REPEATS = 3
BATCH_DURATION = 5.0          # [s] simulated per vehicle in parts 2 and 3 (cost is linear in it)
SWEEP_RUNS = 2 * MAX_CHUNK * (os.cpu_count() or 1)     # two full chunks per core
SWEEP_REPEATS = 3


def best_wall_time(run, repeats: int = REPEATS) -> float:
    """Best of ``repeats`` wall times of ``run()`` [s]."""
    best = float('inf')
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def varied(scenario, count: int) -> list:
    """``count`` copies of the scenario with different x references, so none is trivial."""
    return [dataclasses.replace(scenario, name=f'{scenario.name}-{i}',
                                reference=dataclasses.replace(scenario.reference,
                                                              x=float(x)))
            for i, x in enumerate(np.linspace(1.0, 10.0, count))]


def single_run(scenario, config) -> None:
    rk4_rate = scenario.control_rate * config.substeps
    print(f'1. one run of {scenario.name}: control {scenario.control_rate:g} Hz, '
          f'RK4 {rk4_rate:g} Hz ({config.substeps} substeps), best of {REPEATS}')
    print(f'{"simulated [s]":>14} {"wall [s]":>10} {"real-time factor":>17} {"us per step":>12}')
    simulate(dataclasses.replace(scenario, duration=1.0), config)      # warm-up
    for duration in (5.0, 10.0, 20.0, 40.0, 80.0):
        run = dataclasses.replace(scenario, duration=duration)
        wall = best_wall_time(lambda: simulate(run, config))
        print(f'{duration:>14.0f} {wall:>10.3f} {duration / wall:>17.1f} '
              f'{wall / run.steps * 1e6:>12.1f}')


def batch_sizes(scenario, config) -> None:
    short = dataclasses.replace(scenario, duration=BATCH_DURATION)
    print(f'\n2. one batch in one process, {BATCH_DURATION:g} s each, signals kept: all / '
          f'{"+".join(TRACKS_SIGNALS)} (the fault envelope\'s)')
    print(f'{"batch size":>10} {"sim-s/s all":>12} {"sim-s/s lean":>13} '
          f'{"us per vehicle-step":>20}')
    for size in (1, 16, 64, 256, 1024, 2048):
        scenarios = varied(short, size)
        repeats = 2 if size <= 256 else 1
        full = best_wall_time(lambda: simulate_batch(scenarios, config), repeats)
        lean = best_wall_time(
            lambda: simulate_batch(scenarios, config, signals=TRACKS_SIGNALS), repeats)
        simulated = size * BATCH_DURATION
        print(f'{size:>10} {simulated / full:>12.0f} {simulated / lean:>13.0f} '
              f'{lean / (size * short.steps) * 1e6:>20.2f}')


def sweep(scenario, config) -> None:
    short = dataclasses.replace(scenario, duration=BATCH_DURATION)
    scenarios = varied(short, SWEEP_RUNS)
    workers = os.cpu_count() or 1
    simulated = SWEEP_RUNS * BATCH_DURATION
    print(f'\n3. sweep: {SWEEP_RUNS} runs of {BATCH_DURATION:g} s in {workers} processes '
          f'(batches of up to {MAX_CHUNK}), cost J of each (as the delay search), '
          f'{SWEEP_REPEATS} times')
    rates = []
    for _ in range(SWEEP_REPEATS):
        start = time.perf_counter()
        costs = evaluate_runs(transient_cost, scenarios, config, signals=COST_SIGNALS,
                              workers=workers)
        wall = time.perf_counter() - start
        rates.append(simulated / wall)
        print(f'   {simulated:.0f} simulated s in {wall:.2f} s wall = {simulated / wall:.0f} '
              f'simulated s per wall s in total; {np.isfinite(costs).sum()} finite costs')
    print(f'   median {np.median(rates):.0f} simulated s per wall s')


def main() -> None:
    config = load_model_config()
    scenario = load_scenario('paper_fig4_dsf')
    single_run(scenario, config)
    batch_sizes(scenario, config)
    sweep(scenario, config)


if __name__ == '__main__':
    main()
