"""docs/REPRODUCTION.md is rendered from the saved numbers alone: the committed page is the
render of the committed numbers, byte for byte (no hand edit survives), a number changed in
the results changes the page where it stands (and the verdict that reads it), and the
numbers and figures survive the round trip through their files."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
import shutil
import subprocess
import sys

import numpy as np
import pytest

from quad_ftc_ros.campaigns.sweeps import DelayCurve
from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.evaluation.metrics import AxisMetrics, RunMetrics
from quad_ftc_ros.reports import canvas, results
from quad_ftc_ros.reports.reproduction import render, RENDERERS

REPO = Path(__file__).resolve().parents[2]
RESULTS = REPO / 'docs' / 'results'
PAGE = REPO / 'docs' / 'REPRODUCTION.md'


def test_the_committed_page_is_the_render_of_the_committed_numbers(tmp_path):
    page = render(RESULTS, tmp_path / 'REPRODUCTION.md')
    assert page.read_bytes() == PAGE.read_bytes(), 'docs/REPRODUCTION.md is not the render ' \
        'of docs/results (run quad-ftc report, never edit the page by hand)'
    links = [line.split('](')[1].rstrip(')') for line in page.read_text().splitlines()
             if '](figures/' in line]
    assert len(links) >= 15
    for link in links:
        assert (tmp_path / link).stat().st_size > 10_000, link
    assert sorted(p.name for p in (tmp_path / 'figures').iterdir()) == \
        sorted(p.name for p in (REPO / 'docs' / 'figures').iterdir())


def test_a_number_changed_in_the_results_changes_the_page_where_it_stands(tmp_path):
    copy = tmp_path / 'results'
    shutil.copytree(RESULTS, copy)
    paper = json.loads((copy / 'paper.json').read_text())
    before = render(copy, tmp_path / 'before.md', draw=False).read_text()
    assert '**Holds for settling time and ITAE' in before or \
        '**Does not hold for settling time' in before
    paper['costs']['paper_fig4_dsf'] = 987.65       # DSF's J, far above the plain law's
    (copy / 'paper.json').write_text(json.dumps(paper))
    after = render(copy, tmp_path / 'after.md', draw=False).read_text()
    assert '987.65' not in before and '987.65' in after
    changed = [line for line, old in zip(after.splitlines(), before.splitlines()) if line != old]
    assert changed and all('987.65' in line or 'Does not hold for settling time' in line
                           for line in changed), changed
    assert '**Does not hold for settling time and ITAE' in after


def test_every_section_has_its_results_file():
    assert sorted(p.stem for p in RESULTS.glob('*.json')) == sorted(RENDERERS)


def test_results_read_back_as_measured(tmp_path):
    axis = AxisMetrics(10.0, 1.5, math.inf, 2.0, 3.0, 1e-4, math.nan)
    data = {'metrics': RunMetrics({'x': axis}, 12.5, 0.0, np.array([1.0, 2.0, 3.0, 4.0])),
            'curve': DelayCurve('x', np.array([0.0, 0.005]), np.array([3.0, 2.0]), 0.25),
            'envelope': {1: 0.6, 2: 0.65}, 'by_cell': {('FT-SMC', False, 1.0): (1.0, 2.0)},
            'fault': Fault(rotor=1, k=0.75, start=2.0), 'flags': [True, None, 'text']}
    back = results.load(tmp_path, results.save(tmp_path, 'x', data).stem)
    assert back['metrics'].axes['x'].settling_time == math.inf
    assert math.isnan(back['metrics'].axes['x'].max_deviation)
    assert np.array_equal(back['metrics'].effort_integral, [1.0, 2.0, 3.0, 4.0])
    assert back['curve'].optimum == 0.005 and back['curve'].cost_at(0.0) == 3.0
    assert back['envelope'] == {1: 0.6, 2: 0.65}
    assert back['by_cell'][('FT-SMC', False, 1.0)] == (1.0, 2.0)
    assert back['fault'] == data['fault'] and back['flags'] == [True, None, 'text']
    text = (tmp_path / 'x.json').read_text()
    assert 'Infinity' not in text and 'NaN' not in text          # plain JSON
    with pytest.raises(TypeError, match='Path is not a result value'):
        results.tagged({'where': tmp_path})


def test_a_missing_or_malformed_results_file_is_one_line(tmp_path):
    with pytest.raises(results.ResultsError, match=r'paper.json: no such results file'):
        results.load(tmp_path, 'paper')
    (tmp_path / 'paper.json').write_text('{"costs": ')
    with pytest.raises(results.ResultsError, match=r'paper.json: malformed results'):
        results.load(tmp_path, 'paper')
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'report', '--results',
                           str(tmp_path / 'none'), '--out', str(tmp_path / 'page.md')],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.count('\n') == 1, done.stderr
    assert 'paper.json: no such results file' in done.stderr
    nowhere = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'report', '--out',
                              str(tmp_path / 'no' / 'page.md')], capture_output=True, text=True,
                             timeout=120, cwd=REPO)
    assert nowhere.returncode == 2 and f'--out {tmp_path / "no" / "page.md"}: no folder' in \
        nowhere.stderr, nowhere.stderr


def test_a_figure_is_kept_as_data_thinned_to_what_a_plot_shows_and_drawn_again(tmp_path):
    canvas.SKETCHES.clear()
    fig, axes = canvas.subplots(1, 2, figsize=(6, 3))
    t = np.linspace(0.0, 20.0, 4003)
    axes[0].plot(t, np.sin(t), label='sin')
    image = axes[1].imshow([[0.0, 1.0], [math.nan, 0.5]])
    fig.colorbar(image, ax=axes[1])
    axes[1].hist(np.arange(3000.0), bins=10)            # a histogram's data is kept whole
    fig.savefig(tmp_path / 'a.png', dpi=50)
    sketch = canvas.SKETCHES['a.png']
    plot = next(call for call in sketch['calls'] if call[1] == 'plot')
    assert len(plot[2][0]) == len(plot[2][1]) == 802 and plot[2][0][-1] == 20.0   # 1 in 5
    hist = next(call for call in sketch['calls'] if call[1] == 'hist')
    assert len(hist[2][0]) == 3000
    json.dumps(sketch, allow_nan=False)
    again = canvas.draw(json.loads(json.dumps(sketch)), tmp_path / 'b.png')
    assert (tmp_path / 'a.png').stat().st_size > 1000 and again.stat().st_size > 1000


def test_a_delay_curve_is_saved_with_its_fields_only():
    curve = DelayCurve('y', np.array([0.0, 1.0]), np.array([2.0, 1.0]), 0.5)
    assert set(results.tagged(curve)['fields']) == {f.name for f in dataclasses.fields(curve)}


def test_reproduce_from_an_earlier_refresh_needs_its_bags(tmp_path):
    (tmp_path / 'nominal').mkdir()
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'reproduce', '--reuse',
                           str(tmp_path), '--results', str(tmp_path / 'r'), '--out',
                           str(tmp_path / 'page.md')], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.strip().endswith(f'--reuse {tmp_path}: no bag of paper_fig4_ftsmc, '
                                        'delayed_inferior, paper_fig4_dsf (a folder that '
                                        'quad-ftc reproduce wrote under --bags)'), done.stderr
    assert not (tmp_path / 'r').exists()
