"""What the fault estimator costs per control step, in process and in the graph, against the
oracle it replaces, measured in one run on this machine.

- in process: `simulate` of hover_fault (aftsmc on the oracle), hover_fault_ekf (aftsmc on
  the EKF) and the same on `mm` (the multiple-model test), 20 s, 4000 steps, best of REPEATS;
  and BATCH runs stepped together (`simulate_batch`; ekf and mm each one estimator for the
  batch, as arrays) against the same runs one by one, with the cost per vehicle-step in a
  batch of LARGE;
- in the graph: `quad-ftc run` of both (separate processes, and composed), the loop's wall
  time from the plant's log; median of ROUNDS interleaved rounds.

Run: python benchmarks/bench_estimator.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

import dataclasses
import statistics

from bench_core import best_wall_time, REPEATS
from bench_v2_keys import graph_loop

from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.estimators.registry import parse_estimator
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config

ROUNDS = 3
BATCH = 16
LARGE = 256
PAIR = ('hover_fault', 'hover_fault_ekf')      # the oracle, the EKF; the same flight otherwise


def in_process(config) -> None:
    print(f'in process: {", ".join(PAIR)}, best of {REPEATS}')
    scenarios = {name: load_scenario(name) for name in PAIR}
    simulate(dataclasses.replace(scenarios[PAIR[1]], duration=1.0), config)     # warm-up
    per_step = {name: best_wall_time(lambda: simulate(s, config)) / s.steps * 1e6
                for name, s in scenarios.items()}
    for name in PAIR:
        print(f'  {name:<18} {per_step[name]:>8.1f} us/step')
    print(f'  the EKF adds {per_step[PAIR[1]] - per_step[PAIR[0]]:.1f} us/step '
          f'({per_step[PAIR[1]] / per_step[PAIR[0]]:.2f}x)')
    on_mm = dataclasses.replace(scenarios[PAIR[1]], estimator=parse_estimator('mm', 'bench'))
    mm = best_wall_time(lambda: simulate(on_mm, config)) / on_mm.steps * 1e6
    print(f'  {"the same on mm":<18} {mm:>8.1f} us/step: mm adds {mm - per_step[PAIR[0]]:.1f} '
          f'us/step ({mm / per_step[PAIR[0]]:.2f}x the oracle, {mm / per_step[PAIR[1]]:.2f}x '
          'the EKF)')
    ekf = dataclasses.replace(scenarios[PAIR[1]], duration=5.0)
    many = [dataclasses.replace(ekf, seed=seed, faults=(dataclasses.replace(
        ekf.faults[0], rotor=1 + seed % 4, k=0.6 + 0.02 * seed),)) for seed in range(BATCH)]
    for name in ('ekf', 'mm'):
        on = [dataclasses.replace(s, estimator=parse_estimator(name, 'bench')) for s in many]
        alone = best_wall_time(lambda: [simulate(s, config) for s in on])
        together = best_wall_time(lambda: simulate_batch(on, config))
        big = [dataclasses.replace(s, seed=s.seed + BATCH * i) for i in range(LARGE // BATCH)
               for s in on]
        large = best_wall_time(lambda: simulate_batch(big, config))
        per_alone = alone / (BATCH * ekf.steps) * 1e6
        per_large = large / (LARGE * ekf.steps) * 1e6
        print(f'  {BATCH} {name} runs of {ekf.duration:g} s: one by one {alone:.2f} s, batched '
              f'{together:.2f} s (batched / alone: {together / alone:.2f}); {LARGE} batched: '
              f'{per_large:.1f} us per vehicle-step against {per_alone:.1f} one by one '
              f'({per_alone / per_large:.1f}x faster per vehicle)')


def in_graph() -> None:
    print(f'\nin the graph: quad-ftc run, median of {ROUNDS} interleaved rounds')
    steps = load_scenario(PAIR[0]).steps
    for composed in (False, True):
        walls = {name: [] for name in PAIR}
        for _ in range(ROUNDS):
            for name in PAIR:
                walls[name].append(graph_loop(load_scenario(name).source, composed))
        per_step = {name: statistics.median(w) / steps * 1e6 for name, w in walls.items()}
        mode = 'composed' if composed else 'separate'
        print(f'  {mode:<9} oracle {per_step[PAIR[0]]:>7.1f} us/step, EKF '
              f'{per_step[PAIR[1]]:>7.1f} (+{per_step[PAIR[1]] - per_step[PAIR[0]]:.1f}, '
              f'{per_step[PAIR[1]] / per_step[PAIR[0]]:.2f}x)')


def main() -> None:
    in_process(load_model_config())
    in_graph()


if __name__ == '__main__':
    main()
