"""Figures of a campaign's results: a heat map of a metric (or of the tracking fraction) over two
varied keys, the survivability map, and the distributions of metrics over the random draws."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.reports import canvas

DISTRIBUTION_METRICS = ('J', 'altitude_dip', 'settling_x', 'max_tilt_deg')


def heat_map(columns: dict[str, list], rows_key: str, columns_key: str, metric: str,
             path: Path, title: str) -> Path:
    """``metric`` ('tracks': the fraction that tracks; else its median) over two keys."""
    columns = {**columns, rows_key: _binned(columns[rows_key]),
               columns_key: _binned(columns[columns_key])}
    row_values = sorted(dict.fromkeys(columns[rows_key]), key=_order)
    column_values = sorted(dict.fromkeys(columns[columns_key]), key=_order)
    grid = np.full((len(row_values), len(column_values)), np.nan)
    values = np.array(columns[metric], dtype=float)
    for i, r in enumerate(row_values):
        for j, c in enumerate(column_values):
            mask = np.array([a == r and b == c for a, b in
                             zip(columns[rows_key], columns[columns_key])])
            if mask.any():
                cell = values[mask]
                grid[i, j] = cell.mean() if metric == 'tracks' else np.median(cell)
    fig, ax = canvas.subplots(figsize=(1.0 + 0.6 * len(column_values),
                                       1.5 + 0.45 * len(row_values)))
    if metric == 'tracks':
        image = ax.imshow(grid, origin='lower', cmap='RdYlGn', vmin=0.0, vmax=1.0,
                          aspect='auto')
        label = 'fraction of runs that track'
    else:
        finite = np.where(np.isfinite(grid), grid, np.nan)
        image = ax.imshow(finite, origin='lower', cmap='viridis', aspect='auto')
        label = f'median {metric}'
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, f'{grid[i, j]:.2g}', ha='center', va='center', fontsize=7)
    ax.set_xticks(range(len(column_values)), [_label(v) for v in column_values], rotation=45)
    ax.set_yticks(range(len(row_values)), [_label(v) for v in row_values])
    ax.set_xlabel(columns_key)
    ax.set_ylabel(rows_key)
    ax.set_title(title)
    fig.colorbar(image, ax=ax, label=label)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    canvas.close(fig)
    return path


def distributions(columns: dict[str, list], group_key: str | None, path: Path,
                  title: str, metrics: Sequence[str] = DISTRIBUTION_METRICS) -> Path:
    """Histograms of ``metrics`` over the runs, one series per value of ``group_key``."""
    fig, axes = canvas.subplots(1, len(metrics), figsize=(4.0 * len(metrics), 3.8))
    groups = (sorted(dict.fromkeys(columns[group_key]), key=_order) if group_key else [None])
    for ax, metric in zip(np.atleast_1d(axes), metrics):
        values = np.array(columns[metric], dtype=float)
        finite = values[np.isfinite(values)]
        bins = np.histogram_bin_edges(finite, bins=20) if finite.size else 10
        spread = finite.size and finite.min() > 0 and finite.max() / finite.min() > 100
        if spread:         # a few diverged runs would squash the rest into one bin
            bins = np.geomspace(finite.min(), finite.max(), 30)
            ax.set_xscale('log')
        for group in groups:
            mask = (np.ones(len(values), dtype=bool) if group is None else
                    np.array([v == group for v in columns[group_key]]))
            chosen = values[mask & np.isfinite(values)]
            lost = int((mask & ~np.isfinite(values)).sum())
            ax.hist(chosen, bins=bins, alpha=0.5,
                    label=(f'{_label(group)}' if group is not None else 'all')
                    + (f' ({lost} not finite)' if lost else ''))
        ax.set_title(metric)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    canvas.close(fig)
    return path


def plot_campaign(campaign, table, out_dir: Path, *, metric: str = 'tracks',
                  axes: Sequence[str] | None = None) -> list[Path]:
    """The heat map over two varied keys (default: the first two grid keys, else the first
    two varied ones) and, with random draws, the distributions by the first grid key."""
    columns = table.to_pydict()
    if metric not in columns:
        raise QuadFtcError(f'--metric {metric}: not a column of the results '
                           f'({", ".join(c for c in columns if c != "run_id")})')
    keys = list(axes) if axes else (list(campaign.grid) + list(campaign.vary))[:2]
    for key in keys:
        if key not in columns:
            raise QuadFtcError(f'--axes {key}: not a varied key of the campaign '
                               f'({", ".join(campaign.varied)})')
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    if len(keys) == 2:
        paths.append(heat_map(columns, keys[0], keys[1], metric,
                              out_dir / f'{campaign.name}_{metric}_map.png',
                              f'{campaign.name}: {metric}'))
    if campaign.vary:
        group = next(iter(campaign.grid), None)
        paths.append(distributions(columns, group, out_dir / f'{campaign.name}_distributions.png',
                                   f'{campaign.name}: over {campaign.draws} random draws'))
    return paths


def _binned(values: list, most: int = 12, bins: int = 10) -> list:
    """Numbers with more than ``most`` distinct values (random draws) as the centres of
    ``bins`` equal bins; other values as they are."""
    numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    if not numeric or len(set(values)) <= most:
        return list(values)
    edges = np.linspace(min(values), max(values), bins + 1)
    index = np.clip(np.searchsorted(edges, values, side='right') - 1, 0, bins - 1)
    centres = (edges[:-1] + edges[1:]) / 2
    return [float(f'{centres[i]:.3g}') for i in index]


def _order(value):
    return (0, value, '') if isinstance(value, (int, float)) else (1, 0, str(value))


def _label(value) -> str:
    return f'{value:g}' if isinstance(value, float) else str(value)
