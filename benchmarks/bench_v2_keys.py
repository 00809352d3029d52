"""What the v2 keys cost per control step: the sensor model and the gusts, in process and in
the graph, against the same scenario without them, measured in one run on this machine.

- in process: `simulate` of paper_fig4_dsf (20 s, 4000 steps), plain, with sensor noise and
  dropout, with gusts, with both; best of REPEATS; and a batch of BATCH vehicles per step;
- in the graph: `quad-ftc run` of the same four (separate processes, and composed), the loop's
  wall time from the plant's log; median of ROUNDS interleaved rounds.

Every figure is paired with the plain scenario of the same round; the extra cost is the
difference in microseconds per step.

Run: python benchmarks/bench_v2_keys.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import re
import statistics
import subprocess
import sys
import tempfile

from bench_core import best_wall_time, REPEATS
import numpy as np
import yaml

from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.disturbance import Disturbance
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.sensors import SensorModel
from quad_ftc_ros.core.vehicle import load_model_config

ROUNDS = 3
BATCH = 256
NOISE = {'x': 0.01, 'y': 0.01, 'z': 0.01, 'vx': 0.02, 'vy': 0.02, 'vz': 0.02, 'roll': 0.002,
         'pitch': 0.002, 'yaw': 0.002}
GUSTS = {'force': [0.2, 0.0, 0.0], 'gust': {'std': [0.2, 0.2, 0.05], 'tau': 1.0}}
SENSORS = {'noise': NOISE, 'dropout': 0.02}
VARIANTS = {'plain': {}, 'sensors': {'sensors': SENSORS}, 'gusts': {'disturbance': GUSTS},
            'both': {'sensors': SENSORS, 'disturbance': GUSTS}}


def variant(base, keys: dict):
    """The base scenario with the v2 keys of one variant, seeded."""
    sensors = SensorModel()
    if 'sensors' in keys:
        sensors = SensorModel(noise=np.array([NOISE.get(n, 0.0) for n in STATE_NAMES]),
                              dropout=SENSORS['dropout'])
    disturbance = (Disturbance(force=tuple(GUSTS['force']), gust_std=tuple(GUSTS['gust']['std']),
                               tau=GUSTS['gust']['tau']) if 'disturbance' in keys
                   else Disturbance())
    return dataclasses.replace(base, seed=1, sensors=sensors, disturbance=disturbance)


def in_process(base, config) -> None:
    print(f'in process: {base.name}, {base.steps} steps, best of {REPEATS}')
    print(f'{"variant":<10} {"us/step":>9} {"extra":>8} {"batch us/vehicle-step":>22} '
          f'{"extra":>8}')
    simulate(dataclasses.replace(base, duration=1.0), config)      # warm-up
    single, batch = {}, {}
    for name, keys in VARIANTS.items():
        scenario = variant(base, keys)
        single[name] = best_wall_time(lambda: simulate(scenario, config)) / base.steps * 1e6
        many = [dataclasses.replace(scenario, seed=seed) for seed in range(BATCH)]
        short = [dataclasses.replace(s, duration=2.0) for s in many]
        batch[name] = (best_wall_time(lambda: simulate_batch(short, config, signals=('state',)))
                       / (short[0].steps * BATCH) * 1e6)
        print(f'{name:<10} {single[name]:>9.1f} {single[name] - single["plain"]:>+8.1f} '
              f'{batch[name]:>22.2f} {batch[name] - batch["plain"]:>+8.2f}')


def graph_loop(scenario_file: Path, composed: bool) -> float:
    """Wall seconds of the lockstep loop of one run, from the plant's log."""
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bag'
        done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run',
                               str(scenario_file), '--bag', str(bag),
                               *(['--composed'] if composed else [])],
                              capture_output=True, text=True, timeout=600)
        if done.returncode != 0:
            raise SystemExit(f'graph run failed: {done.stderr.strip()[-500:]}')
        log = (bag / 'run' / ('composed.log' if composed else 'plant.log')).read_text()
        return float(re.search(r'simulated in ([\d.]+) s wall', log).group(1))


def in_graph(base_name: str, steps: int) -> None:
    print(f'\nin the graph: quad-ftc run, median of {ROUNDS} interleaved rounds')
    print(f'{"mode":<10} {"variant":<10} {"us/step":>9} {"extra":>8}')
    source = yaml.safe_load(Path(load_scenario(base_name).source).read_text())
    with tempfile.TemporaryDirectory() as tmp:
        files = {}
        for name, keys in VARIANTS.items():
            files[name] = Path(tmp) / f'{name}.yaml'
            files[name].write_text(yaml.safe_dump({**source, 'name': f'world_{name}', 'seed': 1,
                                                   **keys}))
        for composed in (False, True):
            walls = {name: [] for name in VARIANTS}
            for _ in range(ROUNDS):
                for name in VARIANTS:
                    walls[name].append(graph_loop(files[name], composed))
            per_step = {name: statistics.median(w) / steps * 1e6 for name, w in walls.items()}
            mode = 'composed' if composed else 'separate'
            for name in VARIANTS:
                print(f'{mode:<10} {name:<10} {per_step[name]:>9.1f} '
                      f'{per_step[name] - per_step["plain"]:>+8.1f}')


def main() -> None:
    config = load_model_config()
    base = load_scenario('paper_fig4_dsf')
    in_process(base, config)
    in_graph('paper_fig4_dsf', base.steps)


if __name__ == '__main__':
    main()
