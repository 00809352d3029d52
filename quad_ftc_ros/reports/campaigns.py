"""The campaigns section of docs/REPRODUCTION.md: the bundled campaigns run on Dask, the
survivability map per law and the Monte-Carlo robustness of the built-in laws."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.reports import campaign_figures, figures, verdicts
from quad_ftc_ros.reports.tables import computed_phrase, render_table

SURVIVABILITY_PNG, ROBUSTNESS_PNG = 'survivability.png', 'robustness_mc_distributions.png'


def measure_campaigns(figures_dir: Path, results_root: Path, config: ModelConfig) -> dict:
    """Run both bundled campaigns into ``results_root``, draw into ``figures_dir``; the
    numbers."""
    print('campaigns (Dask, this machine)', flush=True)
    return {'survivability': _survivability(figures_dir, results_root, config),
            'robustness': _robustness(figures_dir, results_root, config),
            'results_root': str(results_root)}


def render_campaigns(r: dict, drawn: set[str]) -> str:
    """The campaigns section from its numbers (``measure_campaigns``)."""
    survivability, headline = _survivability_text(r['survivability'])
    return '\n\n'.join([
        '## Campaigns',
        'The two bundled campaigns (`msg_configs/campaigns/`), run by `quad-ftc campaign` on a '
        'LocalCluster of this machine; their results are Parquet datasets under '
        f'`{r["results_root"]}` (not kept in git).',
        '### Survivability: the fault envelope against the delayed feedback',
        survivability, headline,
        *([f'![survivability](figures/{SURVIVABILITY_PNG})'] if SURVIVABILITY_PNG in drawn
          else []),
        '### Monte-Carlo robustness of the built-in laws',
        _robustness_text(r['robustness']),
        *([f'![robustness](figures/{ROBUSTNESS_PNG})'] if ROBUSTNESS_PNG in drawn else []),
    ])


def _run(name: str, results_root: Path, config: ModelConfig):
    campaign = load_campaign(name)
    table, how = engine.completed(campaign, results_root / campaign.name, config)
    return campaign, table.to_pydict(), how


def _about(campaign, how) -> dict:
    return {**how, 'description': campaign.description, 'draws': campaign.draws,
            'seed': campaign.seed}


def _survivability(figures_dir: Path, results_root: Path, config: ModelConfig) -> dict:
    campaign, columns, done = _run('survivability', results_root, config)
    laws = list(campaign.grid['controller.name'])
    ks = sorted(campaign.grid['faults.0.k'], reverse=True)
    scales = list(campaign.grid['delays.scale'])
    law, k, scale = (np.array(columns[key]) for key in ('controller.name', 'faults.0.k',
                                                         'delays.scale'))
    tracks = np.array(columns['tracks'], dtype=bool)
    maps, lowest = [], {}
    for name in laws:
        fraction = np.array([[tracks[(law == name) & (k == kv) & (scale == sv)].mean()
                              for sv in scales] for kv in ks])
        maps.append((f'{name}: fraction of rotors that track', fraction))
        lowest[name] = {}
        for column, sv in enumerate(scales):
            # walking k down from healthy: the last k at which every rotor tracks
            first_loss = next((row for row in range(len(ks)) if fraction[row, column] < 1.0),
                              len(ks))
            lowest[name][sv] = ks[first_loss - 1] if first_loss else float('nan')
    figures.figure_tracking_maps(maps, ks, scales, figures_dir / SURVIVABILITY_PNG,
                                 row_label='k of the weak rotor',
                                 column_label='Table I delays x')
    return {**_about(campaign, done), 'laws': laws, 'ks': ks, 'scales': scales,
            'lowest': lowest}


def _survivability_text(r: dict) -> tuple[str, str]:
    laws, ks, scales, lowest = r['laws'], r['ks'], r['scales'], r['lowest']
    rows = [[f'`{name}`', *(f'{lowest[name][sv]:.2f}' for sv in scales)] for name in laws]
    text = (f'{r["size"]} runs ({computed_phrase(r)}): {r["description"]} The table gives, '
            'per law and delay scale, the smallest k at which every rotor still tracks (walking '
            'k down from 1).')
    table = render_table(['law', *(f'delays x {sv:g}' for sv in scales)], rows, markdown=True)
    at_table = {name: lowest[name][1.0] for name in laws}
    weakest = min(at_table.values())
    best = [f'`{name}`' for name in verdicts.weakest_rotor_holders(at_table)]
    headline = ('**Where each law stops tracking, at the Table I delays:** every rotor tracks '
                'down to k = ' + ', '.join(f'{at_table[name]:.2f} under `{name}`'
                                            for name in laws)
                + f'; {" and ".join(best)} hold{"s" * (len(best) == 1)} the weakest rotor '
                f'(k = {weakest:.2f}, the grid\'s step there is {_step_at(ks, weakest):.2g}). '
                'Without delay: '
                + ', '.join(f'`{name}` {lowest[name][0.0]:.2f}' for name in laws)
                + '; at twice Table I: '
                + ', '.join(f'`{name}` {lowest[name][2.0]:.2f}' for name in laws) + '.')
    return text + '\n\n' + table, headline


def _step_at(values, value: float) -> float:
    """The spacing of a sorted grid next to one of its values."""
    grid = sorted(values)
    i = grid.index(value)
    return grid[i + 1] - grid[i] if i + 1 < len(grid) else grid[i] - grid[i - 1]


def _robustness(figures_dir: Path, results_root: Path, config: ModelConfig) -> dict:
    campaign, columns, done = _run('robustness_mc', results_root, config)
    law = np.array(columns['controller.name'])
    by_law = {}
    for name in campaign.grid['controller.name']:
        mask = law == name
        cost = np.array(columns['J'], dtype=float)[mask]
        settle = np.array(columns['settling_x'], dtype=float)[mask]
        by_law[name] = {
            'runs': int(mask.sum()),
            'tracks': float(np.array(columns['tracks'], dtype=bool)[mask].mean()),
            'median_J': float(np.median(cost)), 'p90_J': float(np.percentile(cost, 90)),
            'p90_dip': float(np.percentile(np.array(columns['altitude_dip'],
                                                    dtype=float)[mask], 90)),
            'median_settling_x': float(np.median(settle[np.isfinite(settle)]))}
    campaign_figures.distributions(columns, 'controller.name', figures_dir / ROBUSTNESS_PNG,
                                   f'robustness_mc: {campaign.draws} random draws per law')
    return {**_about(campaign, done), 'by_law': by_law}


def _robustness_text(r: dict) -> str:
    rows = [[f'`{name}`', str(s['runs']), f'{s["tracks"]:.0%}', f'{s["median_J"]:.2f}',
             f'{s["p90_J"]:.2f}', f'{s["p90_dip"]:.3f}', f'{s["median_settling_x"]:.2f}']
            for name, s in r['by_law'].items()]
    text = (f'{r["size"]} runs ({computed_phrase(r)}): {r["description"]} Each law meets the same '
            f'{r["draws"]} draws (seed {r["seed"]}).')
    table = render_table(['law', 'runs', 'tracks', 'median J', '90th percentile J',
                          '90th percentile altitude dip [m]', 'median settling x [s]'], rows,
                         markdown=True)
    return text + '\n\n' + table
