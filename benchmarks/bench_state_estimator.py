"""What the rig's sensor path costs per control step, in process and in the graph, against the
true state it replaces, measured in one run on this machine.

Three flights of hover_fault_suite's 5 s (1000 steps), otherwise equal: the true state (the
suite and the estimator taken out), the sensor suite alone (IMU at 1 kHz, mocap at 100 Hz
published, the controller still on the true state), and the suite with the inertial EKF in the
loop.

- in process: `simulate`, best of REPEATS interleaved rounds;
- in a batch: BATCH vehicles of the same flights (their seeds differ) stepped together by
  `simulate_batch`, BATCH_SECONDS each, cost per vehicle-step, best of REPEATS interleaved
  rounds; and the suite + ekf batch against its runs flown one by one;
- in the graph: `quad-ftc run` (separate processes, and composed), the loop's wall time from
  the plant's log; median of ROUNDS interleaved rounds.

Run: python benchmarks/bench_state_estimator.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import statistics
import tempfile

from bench_core import best_wall_time, REPEATS
from bench_v2_keys import graph_loop
import yaml

from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.sensor_suite import SuiteModel
from quad_ftc_ros.core.vehicle import load_model_config

ROUNDS = 3
BASE = 'hover_fault_suite'
BATCH = 256
BATCH_SECONDS = 1.0          # [s] per vehicle in the batch (cost is linear in it)
ALONE = 16                   # runs flown one by one against the batch's cost per vehicle


def variants():
    """(label, scenario) of the three flights."""
    suite = load_scenario(BASE)
    return [('true state', dataclasses.replace(suite, suite=SuiteModel(), state_estimator=None)),
            ('suite only', dataclasses.replace(suite, state_estimator=None)),
            ('suite + ekf', suite)]


def in_process(config) -> None:
    print(f'in process: {BASE} ({load_scenario(BASE).steps} steps), best of {REPEATS} '
          'rounds, the three flights interleaved in each')
    flights = dict(variants())
    for scenario in flights.values():
        simulate(dataclasses.replace(scenario, duration=0.5), config)     # warm-up
    per_step = {label: float('inf') for label in flights}
    for _ in range(REPEATS):
        for label, scenario in flights.items():
            wall = best_wall_time(lambda: simulate(scenario, config), 1)
            per_step[label] = min(per_step[label], wall / scenario.steps * 1e6)
    base = per_step['true state']
    for label, value in per_step.items():
        print(f'  {label:<12} {value:>8.1f} us/step ({value / base:.2f}x)')


def in_batch(config) -> None:
    print(f'\nin a batch of {BATCH} ({BATCH_SECONDS:g} s each, seeds differ), best of '
          f'{REPEATS} rounds, the three flights interleaved in each')
    batches = {label: [dataclasses.replace(scenario, duration=BATCH_SECONDS, seed=seed)
                       for seed in range(BATCH)] for label, scenario in variants()}
    steps = batches['true state'][0].steps
    for runs in batches.values():
        simulate_batch(runs[:4], config)                                     # warm-up
    # (interleaved: this machine's speed drifts within minutes, and a single batch of the
    # true state measured 6.6 and 13.4 us per vehicle-step in two runs of one session)
    per_vehicle_step = {label: float('inf') for label in batches}
    for _ in range(REPEATS):
        for label, runs in batches.items():
            wall = best_wall_time(lambda: simulate_batch(runs, config), 1)
            per_vehicle_step[label] = min(per_vehicle_step[label],
                                          wall / (BATCH * steps) * 1e6)
    runs = batches['suite + ekf']
    alone = best_wall_time(lambda: [simulate(r, config) for r in runs[:ALONE]], 1)
    one_by_one = alone / (ALONE * steps) * 1e6
    base = per_vehicle_step['true state']
    for label, value in per_vehicle_step.items():
        print(f'  {label:<12} {value:>8.1f} us/vehicle-step ({value / base:.2f}x; target '
              'suite + ekf <= 5x)')
    print(f'  suite + ekf one by one: {one_by_one:.1f} us/step, '
          f'{one_by_one / per_vehicle_step["suite + ekf"]:.2f}x the batch\'s per vehicle')


def in_graph() -> None:
    print(f'\nin the graph: quad-ftc run, median of {ROUNDS} interleaved rounds')
    source = yaml.safe_load(Path(load_scenario(BASE).source).read_text())
    steps = load_scenario(BASE).steps
    keys = {'true state': {'sensors': None, 'state_estimator': None},
            'suite only': {'state_estimator': None}, 'suite + ekf': {}}
    with tempfile.TemporaryDirectory() as tmp:
        files = {}
        for label, changes in keys.items():
            files[label] = Path(tmp) / f'{label.replace(" ", "_").replace("+", "")}.yaml'
            data = {**source, **changes}
            files[label].write_text(yaml.safe_dump({k: v for k, v in data.items()
                                                    if v is not None}))
        for composed in (False, True):
            walls = {label: [] for label in keys}
            for _ in range(ROUNDS):
                for label in keys:
                    walls[label].append(graph_loop(files[label], composed))
            per_step = {label: statistics.median(w) / steps * 1e6 for label, w in walls.items()}
            base = per_step['true state']
            mode = 'composed' if composed else 'separate'
            print(f'  {mode:<9} ' + ', '.join(f'{label} {value:.0f} us/step ({value / base:.2f}x)'
                                              for label, value in per_step.items()))


def main() -> None:
    config = load_model_config()
    in_process(config)
    in_batch(config)
    in_graph()


if __name__ == '__main__':
    main()
