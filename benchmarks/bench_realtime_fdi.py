"""How well the fault estimator finds a fault on the wall clock, against how well the machine
kept the pace: the real-time simulated plant flies the newest command it has at each tick, so
a starved machine flies older commands than the ones the estimator pairs with (t_(k-2)), which
no estimator on the commands can know. The graph test judges the pairing of stamps; this prints
what it costs when the pace is lost.

Per run of `fdi_realtime` (a hover, rotor 3 at k = 0.7 from 1 s, aftsmc on the EKF, 3 s): which
command the plant flew over each step (told from the recorded states: the one of the recorded
applied commands that integrates state k-1 into state k), the detection time, isolation,
false alarm, k error and largest yaw. Start it beside other work (another graph, busy loops) to
see the figures move.

Run: python benchmarks/bench_realtime_fdi.py [RUNS]   (prints figures; asserts nothing)
"""

from __future__ import annotations

import collections
from pathlib import Path
import subprocess
import sys
import tempfile

import numpy as np

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.params import config_dir
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.fdi import bag_fdi_metrics

LOOK_BACK = 400        # periods searched for the command a step flew


def flown_lags(bag: Path, config, period_ns: int) -> collections.Counter:
    """Per step k >= 1: how many periods before t_k the command that flew over [t_(k-1), t_k]
    was stamped (None: no recorded command integrates the recorded states)."""
    data = read_bag(bag)
    odometry, applied = data['/quad/odom'], data['/quad/thrust_applied']
    states, lags = odometry.values['state'], collections.Counter()
    for k in range(1, len(odometry)):
        stamp = odometry.stamp_ns[k]
        candidates = np.nonzero((applied.stamp_ns <= stamp)
                                & (applied.stamp_ns >= stamp - LOOK_BACK * period_ns))[0]
        best, lag = np.inf, None
        for i in candidates:
            plant = Plant(config.vehicle, config.rotor, substeps=config.substeps,
                          initial_state=states[k - 1])
            error = np.max(np.abs(plant.step(applied.values['effort'][i], period_ns / 1e9)
                                  - states[k]))
            if error < best:
                best, lag = error, round((stamp - applied.stamp_ns[i]) / period_ns, 1)
        lags[lag if best < 1e-9 else None] += 1
    return lags


def main() -> None:
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    config = load_model_config()
    print(f'{runs} real-time runs of fdi_realtime (rotor 3 at k = 0.7 from 1 s), this machine')
    with tempfile.TemporaryDirectory() as tmp:
        scenario_file = config_dir() / 'scenarios' / 'fdi_realtime.yaml'
        scenario = load_scenario(str(scenario_file))
        for run in range(runs):
            bag = Path(tmp) / f'bag{run}'
            done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run',
                                   str(scenario_file), '--realtime', '--bag', str(bag)],
                                  capture_output=True, text=True)
            if not bag.exists():
                print(f'  run {run}: no bag (exit {done.returncode}): {done.stderr.strip()}')
                continue
            lags = flown_lags(bag, config, scenario.period_ns)
            data = read_bag(bag)
            metrics = bag_fdi_metrics(data, scenario.faults)
            yaw = data['/quad/odom'].values['state'][:, STATE_NAMES.index('yaw')]
            steps = sum(lags.values())
            paired = lags.get(2.0, 0) / steps
            older = sum(n for lag, n in lags.items() if lag is not None and lag > 2) / steps
            print(f'  run {run} (exit {done.returncode}): the plant flew the command of '
                  f't_(k-2) on {paired:.1%} of the steps, an older one on {older:.1%}; '
                  f'detection {metrics.detection_time:.3f} s, isolated '
                  f'{metrics.isolated:.0%}, false alarm {"yes" if metrics.false_alarm else "no"}, '
                  f'k error {metrics.k_error:.3f}, largest |yaw| {np.max(np.abs(yaw)):.3f} rad')


if __name__ == '__main__':
    main()
