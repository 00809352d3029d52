"""The campaigns section of docs/REPRODUCTION.md: the bundled campaigns run on Dask, the
survivability map per law and the Monte-Carlo robustness of the built-in laws."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from quad_ftc_ros.campaigns import engine
from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.params import ModelConfig
from quad_ftc_ros.reports import campaign_figures, figures, verdicts
from quad_ftc_ros.reports.tables import render_table


def campaigns_section(figures_dir: Path, out: Path, results_root: Path,
                      config: ModelConfig) -> str:
    """Run both bundled campaigns into ``results_root``, draw, return the Markdown."""
    print('campaigns (Dask, this machine)', flush=True)
    survivability, survivability_png, headline = _survivability(figures_dir, results_root,
                                                                config)
    robustness, robustness_png = _robustness(figures_dir, results_root, config)
    return '\n\n'.join([
        '## Campaigns',
        'The two bundled campaigns (`msg_configs/campaigns/`), run by `quad-ftc campaign` on a '
        'LocalCluster of this machine; their results are Parquet datasets under '
        f'`{results_root}` (not kept in git).',
        '### Survivability: the fault envelope against the delayed feedback',
        survivability, headline,
        f'![survivability]({survivability_png.relative_to(out).as_posix()})',
        '### Monte-Carlo robustness of the built-in laws',
        robustness, f'![robustness]({robustness_png.relative_to(out).as_posix()})',
    ])


def _run(name: str, results_root: Path, config: ModelConfig):
    campaign = load_campaign(name)
    folder = results_root / name
    done = engine.run_campaign(campaign, folder, config, resume=True)
    return campaign, engine.read_results(folder).to_pydict(), done


def _survivability(figures_dir: Path, results_root: Path, config: ModelConfig):
    campaign, columns, done = _run('survivability', results_root, config)
    laws = campaign.grid['controller.name']
    ks = sorted(campaign.grid['faults.0.k'], reverse=True)
    scales = campaign.grid['delays.scale']
    law, k, scale = (np.array(columns[key]) for key in ('controller.name', 'faults.0.k',
                                                         'delays.scale'))
    tracks = np.array(columns['tracks'], dtype=bool)
    maps, rows, lowest = [], [], {}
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
        rows.append([f'`{name}`', *(f'{lowest[name][sv]:.2f}' for sv in scales)])
    path = figures.figure_tracking_maps(maps, ks, scales, figures_dir / 'survivability.png',
                                        row_label='k of the weak rotor',
                                        column_label='Table I delays x')
    text = (f'{campaign.size} runs ({done["computed"]} computed in {done["wall"]:.1f} s on '
            f'{done["workers"]} workers): {campaign.description} The table gives, per law and '
            'delay scale, the smallest k at which every rotor still tracks (walking k down '
            'from 1).')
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
    return text + '\n\n' + table, path, headline


def _step_at(values, value: float) -> float:
    """The spacing of a sorted grid next to one of its values."""
    grid = sorted(values)
    i = grid.index(value)
    return grid[i + 1] - grid[i] if i + 1 < len(grid) else grid[i] - grid[i - 1]


def _robustness(figures_dir: Path, results_root: Path, config: ModelConfig):
    campaign, columns, done = _run('robustness_mc', results_root, config)
    law = np.array(columns['controller.name'])
    rows = []
    for name in campaign.grid['controller.name']:
        mask = law == name
        tracks = np.array(columns['tracks'], dtype=bool)[mask]
        cost = np.array(columns['J'], dtype=float)[mask]
        dip = np.array(columns['altitude_dip'], dtype=float)[mask]
        settle = np.array(columns['settling_x'], dtype=float)[mask]
        rows.append([f'`{name}`', str(int(mask.sum())), f'{tracks.mean():.0%}',
                     f'{np.median(cost):.2f}', f'{np.percentile(cost, 90):.2f}',
                     f'{np.percentile(dip, 90):.3f}',
                     f'{np.median(settle[np.isfinite(settle)]):.2f}'])
    path = campaign_figures.distributions(columns, 'controller.name',
                              figures_dir / 'robustness_mc_distributions.png',
                              f'robustness_mc: {campaign.draws} random draws per law')
    text = (f'{campaign.size} runs ({done["computed"]} computed in {done["wall"]:.1f} s on '
            f'{done["workers"]} workers): {campaign.description} Each law meets the same '
            f'{campaign.draws} draws (seed {campaign.seed}).')
    table = render_table(['law', 'runs', 'tracks', 'median J', '90th percentile J',
                          '90th percentile altitude dip [m]', 'median settling x [s]'], rows,
                         markdown=True)
    return text + '\n\n' + table, path
