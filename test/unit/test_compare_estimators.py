"""`quad-ftc compare --estimators / --state-estimators`, `compare BAG...` with estimators, and
the campaign's state-estimation columns: each figure is the per-run metric it says it is."""

from __future__ import annotations

import math
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
import yaml

from quad_ftc_ros.bags.reader import read_bag
from quad_ftc_ros.campaigns.engine import campaign_row
from quad_ftc_ros.campaigns.estimators import (
    compare_fault_estimators,
    compare_state_estimators,
    Cost,
    TRUE_STATE,
)
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.evaluation.fdi import bag_fdi_metrics, result_fdi_metrics
from quad_ftc_ros.evaluation.metrics import bag_faults
from quad_ftc_ros.evaluation.state_estimation import result_state_estimation_metrics
from quad_ftc_ros.reports import canvas
from quad_ftc_ros.reports.figures import figure_fault_estimates, figure_state_errors
from quad_ftc_ros.reports.tables import (
    cost_rows,
    fault_estimator_rows,
    state_estimator_rows,
)

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / 'msg_configs' / 'scenarios'
CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']


def shortened(tmp_path: Path, name: str, duration: float, **changes) -> str:
    """A bundled scenario cut to ``duration`` s, as a file."""
    data = yaml.safe_load((SCENARIOS / f'{name}.yaml').read_text())
    data.update(duration=duration, **changes)
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump(data))
    return str(path)


@pytest.fixture(scope='module')
def fault_comparison(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('compare')
    files = [shortened(tmp, 'hover_fault', 2.5), shortened(tmp, 'nominal', 1.0)]
    return files, compare_fault_estimators(['ekf', 'mm'], files)


def test_each_estimators_row_is_the_run_flown_alone_with_that_estimator(fault_comparison):
    files, comparison = fault_comparison
    assert [(run.estimator, Path(run.scenario).name) for run in comparison.runs] == [
        (name, Path(load_scenario(f).name).name) for name in ('ekf', 'mm') for f in files]
    for run, (name, file) in zip(comparison.runs, [(n, f) for n in ('ekf', 'mm')
                                                    for f in files]):
        alone = result_fdi_metrics(simulate(load_scenario(file, estimator=name)))
        assert run.fdi == alone or all(
            a == b or (math.isnan(a) and math.isnan(b))
            for a, b in zip(vars(run.fdi).values(), vars(alone).values())), (name, file)
    faulty = [run for run in comparison.runs if run.scenario == 'hover_fault']
    assert all(run.fdi.isolated == 1.0 for run in faulty)        # both find rotor 1


def test_the_table_states_each_runs_figures(fault_comparison):
    _, comparison = fault_comparison
    for run, row in zip(comparison.runs, fault_estimator_rows(comparison.runs)):
        m = run.fdi
        assert row[0] == f'`{run.estimator}`' and row[1] == f'`{run.scenario}`'
        if math.isnan(m.detection_time):
            assert row[2:5] == ['-', '-', '-']      # nothing to detect in a fault-free run
        else:
            assert row[2] == f'{m.detection_time * 1e3:.0f}'
            assert row[3] == ('yes' if m.isolated else 'no')
            assert row[4] == ('wrong' if m.misclassified else 'right')
        assert row[5] == ('no' if not m.false_alarm else f'yes, from {m.false_alarm_time:.3f} s')
        assert row[6] == f'{m.k_error:.4f}'


def test_the_costs_are_the_oracles_first_then_each_estimators(fault_comparison):
    files, comparison = fault_comparison
    steps = sum(load_scenario(f).steps for f in files)
    assert [c.estimator for c in comparison.costs] == ['oracle', 'ekf', 'mm']
    assert all(c.steps == steps and c.seconds > 0 for c in comparison.costs)
    assert comparison.baseline is comparison.costs[0]
    rows = cost_rows([Cost('a', 100, 0.01), Cost('b', 100, 0.03)])
    assert rows == [['`a`', '100', '100', '1.00'], ['`b`', '100', '300', '3.00']]


def test_the_state_estimators_rows_and_the_campaign_columns_are_the_runs_errors(tmp_path):
    file = shortened(tmp_path, 'hover_fault_suite', 1.5)
    comparison = compare_state_estimators(['ekf'], [file])
    assert [c.estimator for c in comparison.costs] == [TRUE_STATE, 'ekf']
    (run,) = comparison.runs
    result = simulate(load_scenario(file))
    alone = result_state_estimation_metrics(result)
    np.testing.assert_array_equal(run.state.rms, alone.rms)
    np.testing.assert_array_equal(run.state.peak, alone.peak)
    (row,) = state_estimator_rows([run])
    position = alone.largest('position')
    assert position == (max(alone.rms[[0, 2, 4]]), max(alone.peak[[0, 2, 4]]))
    assert row[2] == f'{position[0] * 1e3:.2f} / {position[1] * 1e3:.2f}'
    assert row[7] == f'{alone.stale_time:.3f}'
    campaign = campaign_row(result)
    for column, group in (('est_position_rms', 'position'), ('est_velocity_rms', 'velocity'),
                          ('est_attitude_rms', 'attitude'), ('est_rate_rms', 'angle rates')):
        assert campaign[column] == alone.largest(group)[0] > 0.0, column
    assert campaign['stale_time'] == alone.stale_time
    on_truth = campaign_row(simulate(load_scenario(shortened(tmp_path, 'nominal', 0.5))))
    assert math.isnan(on_truth['est_position_rms']) and math.isnan(on_truth['stale_time'])


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(CLI + list(args), capture_output=True, text=True, cwd=ROOT,
                          timeout=300)


@pytest.mark.parametrize('args, message', [
    (['--laws', 'ftsmc', '--estimators', 'mm'], '--laws and --estimators: give one of them'),
    (['bags/golden/nominal', '--state-estimators', 'ekf'], 'bags and --state-estimators'),
    (['bags/golden/nominal', '--scenarios', 'nominal'], '--scenarios is for --laws'),
    (['bags/golden/nominal', '--plot', 'figures'], '--plot is for --estimators'),
    (['--laws', 'ftsmc', '--plot', 'figures'], '--plot is for --estimators'),
    (['--estimators', 'bogus', '--scenarios', 'nominal'], "'bogus': unknown estimator"),
    (['--estimators', 'oracle', 'mm'], '--estimators oracle: the oracle estimates nothing'),
])
def test_a_compare_that_cannot_be_is_one_line_and_exit_2(args, message):
    done = cli('compare', *args)
    assert done.returncode == 2, done.stdout + done.stderr
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_compare_of_bags_shows_the_estimators_figures_where_the_bags_have_them():
    done = cli('compare', 'bags/golden/hover_fault_ekf', 'bags/golden/hover_fault_suite',
               'bags/golden/nominal')
    assert done.returncode == 0, done.stderr
    fault, state = done.stdout.split('\nfault estimation\n')[1].split('\nstate estimation\n')
    bag = read_bag(ROOT / 'bags/golden/hover_fault_ekf')
    metrics = bag_fdi_metrics(bag, bag_faults(bag))
    header, *rows = fault.strip().splitlines()
    assert header.split() == ['hover_fault_ekf', '(aftsmc)']       # the one bag with estimates
    assert rows[0].split()[-2:] == [f'{metrics.detection_time * 1e3:.0f}', 'ms']
    header, *rows = state.strip().splitlines()
    assert header.split() == ['hover_fault_suite']
    assert rows[0].startswith('position error RMS / peak [mm]')


def test_the_figures_draw_each_estimators_own_trace(fault_comparison, tmp_path):
    _, comparison = fault_comparison
    runs = [run for run in comparison.runs if run.scenario == 'hover_fault']
    path = figure_fault_estimates(runs, tmp_path / 'faults.png')
    lines = [call for call in canvas.SKETCHES[path.name]['calls'] if call[1] == 'plot']
    assert path.is_file() and len(lines) == 4 * (1 + len(runs))   # injected + each, per rotor
    for rotor in range(4):
        injected, *drawn = [call for call in lines if call[0] == rotor]
        assert injected[3]['label'] == 'injected'
        np.testing.assert_allclose(injected[2][1], runs[0].k_true[:, rotor], rtol=1e-5)
        for call, run in zip(drawn, runs):
            assert call[3]['label'] == run.estimator
            np.testing.assert_allclose(call[2][1], run.k_hat[:, rotor], rtol=1e-5, atol=1e-9)


def test_the_state_error_figure_draws_the_worst_axis_of_each_group(tmp_path):
    file = shortened(tmp_path, 'hover_fault_suite', 1.2)
    (run,) = compare_state_estimators(['ekf'], [file]).runs
    result = simulate(load_scenario(file))
    np.testing.assert_allclose(run.error[:, 0], result.state_estimate[:, 0] - result.state[:, 0])
    path = figure_state_errors([run], tmp_path / 'errors.png')
    lines = [call for call in canvas.SKETCHES[path.name]['calls'] if call[1] == 'plot']
    position = np.abs(run.error[:, [0, 2, 4]]).max(axis=1) * 1e3
    np.testing.assert_allclose(lines[0][2][1], position, rtol=1e-5, atol=1e-9)
    assert [call[0] for call in lines] == [0, 1, 2, 3]


def test_compare_plot_writes_a_figure_per_scenario(tmp_path):
    file = shortened(tmp_path, 'hover_fault', 1.5)
    done = cli('compare', '--estimators', 'mm', '--scenarios', file, '--plot',
               str(tmp_path / 'figures'))
    assert done.returncode == 0, done.stderr
    path = tmp_path / 'figures' / 'compare_estimators_hover_fault.png'
    assert f'figure: {path}' in done.stdout and path.is_file()
