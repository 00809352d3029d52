"""Golden bags as the regression oracle: rerun the graph and compare, bless on purpose."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
import shutil
import sys
import tempfile
from typing import Sequence

from quad_ftc_ros.bags.diff import (
    DEFAULT_TOLERANCE,
    diff_recordings,
    first_divergence,
    TopicReport,
)
from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.core.errors import EXIT_OK
from quad_ftc_ros.core.scenario import load_scenario, PAPER_SCENARIOS
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.ros.run.launch import run_graph
from quad_ftc_ros.ros.run.params_files import optional_roles
from quad_ftc_ros.ros.topics import per_step_topics

# The paper's four scenarios under ftsmc, one scenario of each other built-in law, and the
# Fig. 4 task with every v2 scenario key (fig4_real_world), and the active law on the fault
# estimator (hover_fault_ekf), and the controller on the state estimator's estimate from the
# sensor suite (hover_fault_suite).
GOLDEN_SCENARIOS = (*PAPER_SCENARIOS, 'paper_fig4_lqr', 'paper_fig4_aftsmc', 'fig4_real_world',
                    'hover_fault_ekf', 'hover_fault_mm', 'hover_fault_suite')
GOLDEN_COMPRESSION = 'zstd'


def golden_dir() -> Path:
    """bags/golden of the source checkout, else of the working directory."""
    checkout = Path(__file__).resolve().parents[3] / 'bags' / 'golden'
    return checkout if checkout.is_dir() else Path('bags') / 'golden'


def run_into_bag(scenario: str, bag: Path, config: ModelConfig | None = None, *,
           composed: bool = False) -> None:
    """Run a scenario through the graph into a bag; on failure, show what the run printed."""
    captured = io.StringIO()
    with contextlib.redirect_stdout(captured):
        status = run_graph(scenario, bag=bag, config=config, compression=GOLDEN_COMPRESSION,
                           composed=composed)
    if status != EXIT_OK:
        sys.stdout.write(captured.getvalue())
        raise RuntimeError(f'{scenario}: the graph run failed (status {status})')


def compare_with_golden(scenario: str, golden: Path, config: ModelConfig | None = None,
                        tolerance: float = DEFAULT_TOLERANCE, *,
                        composed: bool = False) -> list[TopicReport]:
    """Rerun ``scenario`` through the graph and compare every per-step topic with ``golden``."""
    with tempfile.TemporaryDirectory(prefix=f'quad-ftc-regress-{scenario}-') as tmp:
        bag = Path(tmp) / scenario
        run_into_bag(scenario, bag, config, composed=composed)
        return diff_recordings(read_bag(golden).topics, read_bag(bag).topics,
                                  scenario_topics(scenario), tolerance)


def scenario_topics(scenario: str) -> list[str]:
    """The per-step topics of a run of ``scenario``, its optional ones included."""
    return per_step_topics(optional=optional_roles(load_scenario(scenario)))


def verdict(name: str, reports: Sequence[TopicReport]) -> str:
    """One line: PASS, or FAIL with the first divergence."""
    divergence = first_divergence(reports)
    if divergence is None:
        worst = max(r.max_abs_diff for r in reports)
        return f'PASS {name}: {len(reports)} topics equal (max abs diff {worst:.3g})'
    return f'FAIL {name}: first divergence: {divergence}'


def bless(scenarios: Sequence[str], directory: Path, config: ModelConfig | None = None) -> None:
    """Re-record golden bags and print, per topic, how far they moved from the old ones."""
    directory.mkdir(parents=True, exist_ok=True)
    for scenario in scenarios:
        target = directory / load_scenario(scenario).name
        with tempfile.TemporaryDirectory(prefix=f'quad-ftc-bless-{target.name}-') as tmp:
            fresh = Path(tmp) / target.name
            run_into_bag(scenario, fresh, config)
            shutil.rmtree(fresh / 'run' / 'ros_log', ignore_errors=True)
            for log in (fresh / 'run').glob('*.log'):
                log.unlink()
            if (target / 'metadata.yaml').is_file():
                reports = diff_recordings(read_bag(target).topics, read_bag(fresh).topics,
                                             scenario_topics(scenario), 0.0)
                print(f'{target.name}: changes against the previous golden bag')
                for report in reports:
                    print(f'  {report.topic:<22} max abs diff {report.max_abs_diff:.3g}')
            else:
                print(f'{target.name}: new golden bag')
            shutil.rmtree(target, ignore_errors=True)
            shutil.copytree(fresh, target)
            mcap = next(target.glob('*.mcap'))
            print(f'  written {target} ({mcap.stat().st_size / 1e6:.2f} MB)')
