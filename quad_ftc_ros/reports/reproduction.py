"""docs/REPRODUCTION.md in two steps: ``measure`` runs the studies and saves every number the
page states (reports.results: one JSON file per section, with the figures' data), ``render``
draws the figures and writes the page from those files alone, in seconds. The verdict
sentences are computed from the numbers at render (reports.verdicts), so a page cannot say
what its numbers do not; a test renders the committed numbers and requires the committed page.
Recording the paper scenarios' bags is the graph's (``quad-ftc reproduce``,
quad_ftc_ros.ros.run.reproduce)."""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import tempfile
import time

from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.reports import canvas, results
from quad_ftc_ros.reports.campaigns import measure_campaigns, render_campaigns
from quad_ftc_ros.reports.certification import measure_certification, render_certification
from quad_ftc_ros.reports.fdi import measure_fdi, render_fdi
from quad_ftc_ros.reports.flight_logs import measure_flight_logs, render_flight_logs
from quad_ftc_ros.reports.laws import measure_laws, render_laws
from quad_ftc_ros.reports.paper import measure_paper, render_paper
from quad_ftc_ros.reports.rig import measure_rig, render_rig
from quad_ftc_ros.reports.robustness import measure_robustness, render_robustness
from quad_ftc_ros.reports.state_estimation import (
    measure_state_estimation,
    render_state_estimation,
)

RENDERERS = {'paper': render_paper, 'laws': render_laws, 'robustness': render_robustness,
             'campaigns': render_campaigns, 'fdi': render_fdi,
             'certification': render_certification,
             'state_estimation': render_state_estimation, 'rig': render_rig,
             'flight_logs': render_flight_logs}     # in the page's order


def measure(results_dir: Path, bag_dir: Path, *, started: float) -> list[Path]:
    """Run every study (the paper section from the bags in ``bag_dir``, one folder per paper
    scenario; the campaigns into ``bag_dir/campaigns``) and save its numbers and figures'
    data under ``results_dir``. ``started``: the monotonic time the refresh began."""
    config = load_model_config()
    measured: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix='quad-ftc-measure-') as tmp:
        figures_dir = Path(tmp)

        def section(name: str, run) -> dict:
            canvas.SKETCHES.clear()
            data = run()
            measured[name] = {**data, 'figures': dict(canvas.SKETCHES)}
            results.save(results_dir, name, measured[name])   # kept should a later one fail
            return data

        paper = section('paper', lambda: measure_paper(bag_dir, figures_dir, config))
        section('laws', lambda: measure_laws(figures_dir, config,
                                             paper['envelopes']['paper_fig4_ftsmc'],
                                             paper['bound']))
        section('robustness', lambda: measure_robustness(figures_dir, config))
        section('campaigns', lambda: measure_campaigns(figures_dir, bag_dir / 'campaigns',
                                                       config))
        section('fdi', lambda: measure_fdi(figures_dir, bag_dir / 'campaigns', config))
        section('certification', lambda: measure_certification(figures_dir,
                                                               bag_dir / 'campaigns', config))
        section('state_estimation', lambda: measure_state_estimation(config))
        section('rig', lambda: measure_rig(bag_dir / 'campaigns', config))
        section('flight_logs', measure_flight_logs)
    measured['paper'].update(minutes=(time.monotonic() - started) / 60, cores=os.cpu_count())
    results.save(results_dir, 'paper', measured['paper'])
    return [results_dir / f'{name}.json' for name in measured]


def render(results_dir: Path, out: Path, *, draw: bool = True) -> Path:
    """The page ``out`` and its figures (``out``'s folder / figures; ``draw`` False: the page
    alone, its text is the same) from the numbers under ``results_dir`` alone."""
    loaded = {name: results.load(results_dir, name) for name in RENDERERS}
    figures_dir = out.parent / 'figures'
    if draw:
        shutil.rmtree(figures_dir, ignore_errors=True)
        figures_dir.mkdir(parents=True)
    texts = []
    for name, render_section in RENDERERS.items():
        data = loaded[name]
        for file, sketch in data.get('figures', {}).items() if draw else ():
            canvas.draw(sketch, figures_dir / file)
        texts.append(render_section(data, set(data.get('figures', {}))))
    out.write_text('\n\n'.join(texts) + '\n')
    return out
