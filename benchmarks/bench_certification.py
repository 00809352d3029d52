"""The certification campaign's time: fdi_certify's three files (10,100 runs of 5 s) flown on
`mm` on a LocalCluster of this machine's cores, against the target of 10 minutes on a 2-core
machine; the same draws on the oracle and on `ekf` (reports.certification), each one's wall,
runs per second and cost per run-step (wall x workers / steps), in one run.

Run: python benchmarks/bench_certification.py   (prints figures; asserts nothing; ~20 min
here)
"""

from __future__ import annotations

import os
from pathlib import Path
import tempfile

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.reports.certification import CERTIFY, steps, with_estimator


def main() -> None:
    config = load_model_config()
    print(f'fdi_certify ({", ".join(CERTIFY)}) on {os.cpu_count()} cores')
    with tempfile.TemporaryDirectory(prefix='quad-ftc-bench-') as tmp:
        for estimator in ('mm', 'oracle', 'ekf'):
            runs = wall = run_steps = 0.0
            workers = 1
            for name in CERTIFY:
                flown = with_estimator(load_campaign(name), estimator)
                done = engine.run_campaign(flown, Path(tmp) / f'{name}-{estimator}', config)
                runs += done['computed']
                wall += done['wall']
                run_steps += done['computed'] * steps(flown)
                workers = done['workers']
            print(f'  {estimator:<7} {runs:>6.0f} runs in {wall:7.1f} s ({runs / wall:6.1f} '
                  f'runs/s, {wall * workers / run_steps * 1e6:6.1f} us per run-step on {workers} '
                  f'workers)' + (f'; target <= 600 s: {"met" if wall <= 600 else "missed"}'
                                 if estimator == 'mm' else ''), flush=True)


if __name__ == '__main__':
    main()
