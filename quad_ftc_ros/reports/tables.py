"""Every table the project prints or writes: one renderer (aligned text for a terminal, or
Markdown for a page) and the header and rows of each table, built from numbers already
computed."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from quad_ftc_ros.evaluation.state_estimation import GROUPS as STATE_GROUPS

ENVELOPE_HEADER = ['rotor 1', 'rotor 2', 'rotor 3', 'rotor 4', 'physical bound']
COMPARISON_HEADER = ['law', 'scenario', 'settling 2 % x / y [s]', 'overshoot x / y [%]',
                     'altitude dip [m]', 'attitude peak after the fault [deg]',
                     'recovery (1 cm) [s]', 'J', 'tracks']
DELAY_SEARCH_HEADER = ['state', 'Table I [s]', 'search optimum [s]', 'J at 0', 'J at Table I',
                       'J at optimum', 'shape of J(tau)']
CAMPAIGN_HEADER = ['key', 'value', 'runs', 'tracks', 'median J']
FAULT_ESTIMATOR_HEADER = ['estimator', 'scenario', 'detection [ms]', 'isolated', 'kind',
                          'false alarm', 'k_hat error, last 2 s (RMS)', 'NEES of k_hat']
STATE_ESTIMATOR_HEADER = ['estimator', 'scenario', 'position RMS / peak [mm]',
                          'velocity RMS / peak [mm/s]', 'attitude RMS / peak [mrad]',
                          'rate RMS / peak [mrad/s]', 'warnings (time raised [s])', 'fallback [s]']
COST_HEADER = ['estimator', 'steps', 'wall time per step [us]', 'x the baseline']


def render_table(header: Sequence[str] | None, rows: Sequence[Sequence[str]], *,
                 markdown: bool = False, indent: str = '') -> str:
    """``rows`` under ``header`` (None: no header line): a Markdown table, or aligned plain
    text columns for a terminal (code marks dropped)."""
    if markdown:
        lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
        return '\n'.join(lines + ['| ' + ' | '.join(row) + ' |' for row in rows])
    cells = ([list(header)] if header is not None else []) + [
        [str(c).strip('`') for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]
    return '\n'.join(indent + '  '.join(c.ljust(w) for c, w in zip(row, widths)).rstrip()
                     for row in cells)


def computed_phrase(campaign: dict) -> str:
    """How a campaign's rows came to be: the ones computed now, in how long on how many
    workers, or (none computed) all resumed from the rows of an earlier refresh."""
    if campaign['computed'] == 0:
        return f'all {campaign["size"]} resumed from the rows of an earlier refresh'
    return (f'{campaign["computed"]} computed in {campaign["wall"]:.1f} s on '
            f'{campaign["workers"]} workers')


def print_metrics(title: str, metrics) -> None:
    """A RunMetrics as a titled two-column table."""
    print(title)
    print(render_table(None, metrics.rows(), indent='  '))


def metrics_side_by_side(labels: Sequence[str], metrics: Sequence) -> str:
    """Several runs' metrics (each with ``rows()``) as columns, one row per figure any of
    them has ('-' where one lacks it)."""
    tables = [dict(m.rows()) for m in metrics]
    keys = dict.fromkeys(key for table in tables for key in table)
    rows = [[key, *(table.get(key, '-') for table in tables)] for key in keys]
    return render_table(['', *labels], rows)


def envelope_rows(envelopes: dict[str, dict[int, float]], bound: float) -> list[list[str]]:
    """One row per law or scenario: smallest tracking k of rotors 1-4 and the physical
    bound (under ENVELOPE_HEADER, after a first column that names the row)."""
    return [[f'`{name}`', *(f'{env[r]:.2f}' for r in (1, 2, 3, 4)), f'{bound:.3f}']
            for name, env in envelopes.items()]


def comparison_rows(runs: Sequence) -> list[list[str]]:
    """One row of COMPARISON_HEADER per LawRun."""
    rows = []
    for run in runs:
        x, y, z = (run.metrics.axes[a] for a in ('x', 'y', 'z'))
        settle = (f'{x.settling_time:.2f} / {y.settling_time:.2f}'
                  if x.step != 0.0 else '-')
        overshoot = f'{x.overshoot:.2f} / {y.overshoot:.2f}' if x.step != 0.0 else '-'
        rows.append([f'`{run.law}`', f'`{run.scenario}`', settle, overshoot,
                     f'{z.max_deviation:.3f}', f'{run.attitude_peak_deg:.2f}',
                     f'{run.recovery_time:.2f}', f'{run.cost:.2f}',
                     'yes' if run.tracks else 'no'])
    return rows


def fault_estimator_rows(runs: Sequence) -> list[list[str]]:
    """One row of FAULT_ESTIMATOR_HEADER per EstimatorRun (campaigns.estimators); '-' where
    the run has no fault to detect, isolate or classify."""
    def ms(value: float) -> str:
        return '-' if math.isnan(value) else 'never' if math.isinf(value) else f'{value * 1e3:.0f}'

    def flag(value: float, yes: str = 'yes', no: str = 'no') -> str:
        return '-' if math.isnan(value) else yes if value else no
    rows = []
    for run in runs:
        m = run.fdi
        rows.append([f'`{run.estimator}`', f'`{run.scenario}`', ms(m.detection_time),
                     flag(m.isolated), flag(m.misclassified, 'wrong', 'right'),
                     f'yes, from {m.false_alarm_time:.3f} s' if m.false_alarm else 'no',
                     f'{m.k_error:.4f}', '-' if math.isnan(m.nees) else f'{m.nees:.3g}'])
    return rows


def state_estimator_rows(runs: Sequence) -> list[list[str]]:
    """One row of STATE_ESTIMATOR_HEADER per EstimatorRun: each group's RMS and peak on its
    worst axis, each sensor warning with the time it was raised, the fallback's time."""
    rows = []
    for run in runs:
        m = run.state
        groups = [m.largest(label) for label, *_ in STATE_GROUPS]
        raised = ', '.join(f'{name} {span:.3f}' for name, (_, span) in m.warnings.items())
        rows.append([f'`{run.estimator}`', f'`{run.scenario}`',
                     *(f'{rms * 1e3:.2f} / {peak * 1e3:.2f}' for rms, peak in groups),
                     raised or 'none', f'{m.stale_time:.3f}'])
    return rows


def cost_rows(costs: Sequence) -> list[list[str]]:
    """One row of COST_HEADER per Cost (campaigns.estimators), the first the baseline's."""
    base = costs[0].per_step
    return [[f'`{cost.estimator}`', str(cost.steps), f'{cost.per_step * 1e6:.0f}',
             f'{cost.per_step / base:.2f}'] for cost in costs]


def delay_search_rows(curves: Sequence) -> list[list[str]]:
    """One row of DELAY_SEARCH_HEADER per DelayCurve: state, Table I delay, the optimum, J at
    0, at Table I, at the optimum, and the curve's shape."""
    return [[curve.state, f'{curve.base_delay:g}', f'{curve.optimum:g}',
             f'{curve.costs[0]:.2f}', f'{curve.cost_at(curve.base_delay):.2f}',
             f'{curve.costs.min():.2f}', curve.shape] for curve in curves]


def campaign_rows(grid_keys: Sequence[str], table) -> list[list[str]]:
    """CAMPAIGN_HEADER rows of a results table: all runs, then per value of each grid key:
    runs, tracking fraction, median J."""
    columns = table.to_pydict()
    tracked = np.array(columns['tracks'], dtype=bool)
    cost = np.array(columns['J'], dtype=float)
    rows = [['all', '', str(len(tracked)), f'{tracked.mean():.0%}',
             f'{np.median(cost):.2f}']]
    for path in grid_keys:
        values = columns[path]
        for value in dict.fromkeys(values):
            mask = np.array([v == value for v in values])
            rows.append([path, str(value), str(int(mask.sum())), f'{tracked[mask].mean():.0%}',
                         f'{np.median(cost[mask]):.2f}'])
    return rows
