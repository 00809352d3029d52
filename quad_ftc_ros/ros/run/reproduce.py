"""``quad-ftc reproduce``: record the paper's scenarios through the graph, then measure the
numbers of docs/REPRODUCTION.md from those bags and fresh studies
(quad_ftc_ros.reports.reproduction)."""

from __future__ import annotations

import datetime
from pathlib import Path
import time

from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.scenario import PAPER_SCENARIOS
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.reports.reproduction import measure
from quad_ftc_ros.ros.run.golden import run_into_bag


def reproduce(results_dir: Path, bags_root: Path, *, reuse: Path | None = None) -> list[Path]:
    """Fresh bags of the paper scenarios under ``bags_root`` (or those of an earlier refresh,
    ``reuse``, whose campaigns' finished rows are kept too), then every number of the page
    under ``results_dir``; returns the files written."""
    started = time.monotonic()
    if reuse is not None:
        missing = [name for name in PAPER_SCENARIOS if not (reuse / name).is_dir()]
        if missing:
            raise QuadFtcError(f'--reuse {reuse}: no bag of {", ".join(missing)} (a folder '
                               'that quad-ftc reproduce wrote under --bags)')
        return measure(results_dir, reuse, started=started)
    config = load_model_config()
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    bag_dir = bags_root / f'reproduce-{stamp}'
    for name in PAPER_SCENARIOS:
        print(f'recording {name} through the graph', flush=True)
        run_into_bag(name, bag_dir / name, config)
    return measure(results_dir, bag_dir, started=started)
