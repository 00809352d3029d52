"""Figures and the metrics table from bags (the golden bags serve as input)."""

from __future__ import annotations

import subprocess
import sys

import matplotlib.image
import pytest

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.reports import canvas, figures
from quad_ftc_ros.ros.run.golden import golden_dir

BAGS = [golden_dir() / 'paper_fig4_ftsmc', golden_dir() / 'paper_fig4_dsf']


def panels_and_labels(sketch: dict) -> tuple[int, list[str]]:
    """A saved figure's visible panels and the labels of its first panel's lines."""
    hidden = {call[0] for call in sketch['calls'] if call[1] == 'set_visible'}
    axes = sketch['layout']['nrows'] * sketch['layout']['ncols']
    return axes - len(hidden), [call[3]['label'] for call in sketch['calls']
                                if call[0] == 0 and call[1] == 'plot']


def test_plot_writes_the_paper_figures_with_four_panels_for_two_bags(tmp_path):
    canvas.SKETCHES.clear()
    written = figures.plot_bags(BAGS, tmp_path)
    names = {path.name for path in written}
    assert {'fig4_attitude_position.png', 'fig5_control_efforts.png',
            'thrusts_paper_fig4_ftsmc.png', 'delays_paper_fig4_dsf.png'} <= names
    assert panels_and_labels(canvas.SKETCHES['fig4_attitude_position.png']) == \
        (4, ['paper_fig4_ftsmc', 'paper_fig4_dsf'])
    assert panels_and_labels(canvas.SKETCHES['fig5_control_efforts.png'])[0] == 4
    for path in written:
        image = matplotlib.image.imread(path)
        assert image.shape[0] > 400 and image.std() > 0.01, path.name


def metric_lines(text: str) -> dict[str, str]:
    rows = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 2 and ('[' in line or 'integral' in line):
            rows[' '.join(parts[:-1])] = parts[-1]
    return rows


@pytest.mark.slow
@pytest.mark.parametrize('scenario', ['paper_fig4_dsf'])
def test_compare_on_a_golden_bag_gives_the_metrics_of_sim(scenario):
    run = [sys.executable, '-m', 'quad_ftc_ros.cli']
    compared = subprocess.run(run + ['compare', str(golden_dir() / scenario)],
                              capture_output=True, text=True, timeout=120)
    simulated = subprocess.run(run + ['sim', scenario], capture_output=True, text=True,
                               timeout=120)
    assert compared.returncode == 0 and simulated.returncode == 0, compared.stderr
    from_bag, from_sim = metric_lines(compared.stdout), metric_lines(simulated.stdout)
    assert len(from_sim) >= 20
    assert from_bag == from_sim


def test_bag_reader_gives_arrays_in_the_paper_order():
    bag = read_bag(golden_dir() / 'paper_fig4_dsf', topics=['/quad/odom'])
    state = bag['/quad/odom'].values['state']
    assert state.shape == (4000, 12)
    assert abs(state[-1, 0] - 10.0) < 1e-3 and abs(state[-1, 2] - 10.0) < 1e-3
