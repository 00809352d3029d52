"""``quad-ftc reproduce``: record the paper's scenarios through the graph, then render
docs/REPRODUCTION.md from those bags and fresh studies (quad_ftc_ros.reports.paper)."""

from __future__ import annotations

import datetime
from pathlib import Path
import time

from quad_ftc_ros.core.params import load_model_config
from quad_ftc_ros.core.scenario import PAPER_SCENARIOS
from quad_ftc_ros.reports.paper import write_reproduction
from quad_ftc_ros.ros.run.golden import run_into_bag


def reproduce(out: Path, bags_root: Path) -> Path:
    """Fresh bags of the paper scenarios under ``bags_root``, then the page and its figures
    under ``out``; returns the page's path."""
    started = time.monotonic()
    config = load_model_config()
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    bag_dir = bags_root / f'reproduce-{stamp}'
    for name in PAPER_SCENARIOS:
        print(f'recording {name} through the graph', flush=True)
        run_into_bag(name, bag_dir / name, config)
    return write_reproduction(out, bag_dir, started=started)
