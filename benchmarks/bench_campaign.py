"""Campaign throughput on Dask against the bare batch core, measured in one run on this machine.

Simulated seconds per wall second (sim-s/s) of the same runs (the bundled survivability
campaign's grid at one law, 200 runs of 20 s) evaluated
- bare: the batch core in this process (`chunk_rows`: simulate_batch and the rows), chunk
  by chunk, one core;
- campaign: `run_campaign` on a LocalCluster of 1 and of 2 workers (Parquet part per chunk),
  the chunks of the same size as the bare run's.

Ratios: campaign (1 worker) / bare, both on one core (target >= 0.85: what Dask, the transfers
and the Parquet writes cost); 2 workers / 1 worker (target >= 1.7 on a 2-core machine).
ROUNDS interleaved rounds (bare, 1 worker, 2 workers each: this machine's speed drifts by
~10 % over a minute); each ratio pairs the figures of one round, and the median is printed.
The cluster's start and its workers' imports are not counted (paid once per campaign,
~2 s); the campaign's wall is from the first task to the last part written.

Run: python benchmarks/bench_campaign.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
import statistics
import tempfile
import time

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.vehicle import load_model_config

ROUNDS = 5
CHUNK = 100           # runs per task: two tasks for two workers


def the_campaign():
    """survivability at one law: 4 rotors x 10 k x 5 delay scales = 200 runs of 20 s."""
    full = load_campaign('survivability')
    grid = {path: values for path, values in full.grid.items() if path != 'controller.name'}
    return dataclasses.replace(full, name='bench', grid=grid)


def bare(campaign, config) -> float:
    """Wall seconds of the batch core alone, chunk by chunk."""
    runs = campaign.runs()
    tasks = [([(run.run_id, campaign.scenario(run)) for run in runs[i:i + CHUNK]], config)
             for i in range(0, len(runs), CHUNK)]
    start = time.perf_counter()
    for task in tasks:
        engine.chunk_rows(task)
    return time.perf_counter() - start


def on_cluster(campaign, config, workers: int) -> float:
    """Wall seconds of run_campaign on a LocalCluster already started."""
    with tempfile.TemporaryDirectory() as tmp:
        done = engine.run_campaign(campaign, Path(tmp) / 'out', config, workers=workers,
                                   chunk=CHUNK)
    return done['wall']


def main() -> None:
    config = load_model_config()
    campaign = the_campaign()
    simulated = campaign.size * campaign.scenario(campaign.runs()[0]).duration
    print(f'{campaign.size} runs, {simulated:.0f} simulated s, chunks of {CHUNK}; '
          f'{os.cpu_count()} cores; {ROUNDS} interleaved rounds')
    names = ('bare', 'campaign, 1 worker', 'campaign, 2 workers')
    walls: dict[str, list[float]] = {name: [] for name in names}
    for _ in range(ROUNDS):
        walls['bare'].append(bare(campaign, config))
        walls['campaign, 1 worker'].append(on_cluster(campaign, config, 1))
        walls['campaign, 2 workers'].append(on_cluster(campaign, config, 2))
    print(f'{"":<22} {"median wall [s]":>16} {"sim-s/s":>9}')
    for name in names:
        wall = statistics.median(walls[name])
        print(f'{name:<22} {wall:>16.2f} {simulated / wall:>9.0f}')
    overhead = [b / one for b, one in zip(walls['bare'], walls['campaign, 1 worker'])]
    scaling = [one / two for one, two in zip(walls['campaign, 1 worker'],
                                             walls['campaign, 2 workers'])]
    print(f'campaign (1 worker) / bare: {statistics.median(overhead):.2f} '
          f'(rounds {", ".join(f"{r:.2f}" for r in overhead)}; target >= 0.85)')
    print(f'2 workers / 1 worker:       {statistics.median(scaling):.2f} '
          f'(rounds {", ".join(f"{r:.2f}" for r in scaling)}; target >= 1.7)')


if __name__ == '__main__':
    main()
