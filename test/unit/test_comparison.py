"""Control laws side by side: the rows, the recovery time, and the computed verdict."""

from __future__ import annotations

import dataclasses
import math

import pytest

from quad_ftc_ros.campaigns import laws
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.evaluation.metrics import RECOVERY_BAND
from quad_ftc_ros.reports import laws as laws_report
from quad_ftc_ros.reports.tables import comparison_rows

CONFIG = load_model_config()
pytestmark = pytest.mark.slow          # the laws fly on the Dask workers of this machine


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """Every law on a 6 s hover fault and a 6 s Fig. 4, one process (in-process loop)."""
    folder = tmp_path_factory.mktemp('scenarios')
    names = []
    for name in (laws.HOVER_FAULT, 'paper_fig4_ftsmc'):
        scenario = load_scenario(name)
        path = folder / f'{name}.yaml'
        path.write_text(open(scenario.source).read().replace('duration: 20.0', 'duration: 6.0'))
        names.append(str(path))
    return laws.fly_laws(laws.LAWS, names, CONFIG)


def test_the_active_law_recovers_from_a_hover_fault_at_once_and_the_passive_one_later(runs):
    by = {(run.law, run.scenario): run for run in runs}
    assert len(runs) == 6
    passive, active = by['ftsmc', 'hover_fault'], by['aftsmc', 'hover_fault']
    assert active.recovery_time == 0.0 < passive.recovery_time
    assert active.metrics.axes['z'].max_deviation < 0.01 < passive.metrics.axes['z'].max_deviation
    assert math.isinf(by['lqr', 'hover_fault'].recovery_time)   # a steady offset
    rows = comparison_rows(runs)
    assert [row[0] for row in rows] == ['`ftsmc`'] * 2 + ['`lqr`'] * 2 + ['`aftsmc`'] * 2
    assert rows[0][2] == '-'              # no settling time for the hover (no step)


def test_the_verdict_is_computed_from_the_runs(runs):
    by = {(run.law, run.scenario): run for run in runs}
    for name in ('nominal', 'delayed_inferior', 'paper_fig4_dsf'):   # stand-ins for the table
        for law in laws.LAWS:
            by[law, name] = dataclasses.replace(by[law, 'paper_fig4_ftsmc'], scenario=name)
    envelopes = {'ftsmc': {1: 0.65, 2: 0.64, 3: 0.64, 4: 0.65},
                 'aftsmc': {r: 0.64 for r in (1, 2, 3, 4)}, 'lqr': {r: 0.99 for r in (1, 2, 3, 4)}}
    text = laws_report._verdict(by, envelopes, 0.628, RECOVERY_BAND)
    assert text.startswith('**Active against passive: the active law wins the fault transient; '
                           'the envelope moves by at most 0.01 in k.**')
    assert 'widens it on rotor(s) 1, 4' in text and 'tracks only down to k = 0.99' in text
