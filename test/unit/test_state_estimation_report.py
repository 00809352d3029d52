"""The state-estimation section of docs/REPRODUCTION.md: its verdicts come from its tables."""

from __future__ import annotations

import re

import pytest

from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.reports import state_estimation

CONFIG = load_model_config()


def rows(table: str) -> list[list[str]]:
    return [[c.strip() for c in line.strip('|').split('|')] for line in table.splitlines()[2:]]


@pytest.mark.slow
def test_the_sensor_fault_verdict_counts_what_its_table_shows():
    table, sentence = state_estimation.sensor_faults_text(
        state_estimation.sensor_faults(CONFIG, load_scenario('hover_fault_suite')))
    body = rows(table)
    faults = [row for row in body if row[0] != 'none']
    warned = sum(row[4] != '-' for row in faults)
    kept = sum(row[6] == 'yes' for row in faults)
    assert sentence.startswith(f'**{warned} of {len(faults)} sensor faults raise a named '
                               f'warning')
    assert f'keeps its hover through {kept} of them' in sentence
    lost = next(row for row in body if row[0] == 'mocap lost for good')
    assert float(lost[5]) > 0.0 and 'went stale' in sentence
    assert re.search(rf'flew the last {float(lost[5]):.1f} s', sentence)
    frozen = next(row for row in body if row[0] == 'mocap frozen 1 s')
    assert 'mocap_frozen (2.015 s)' in frozen[4]


def test_the_claims_verdict_compares_the_true_state_with_the_estimate():
    """With runs whose costs are swapped on the estimate, claim 3 turns."""
    def run(cost):
        return {'cost': cost, 'settle': cost, 'final': 0.0, 'tracks': True}
    truth = {'nominal': run(1.0), 'paper_fig4_ftsmc': run(2.0), 'delayed_inferior': run(3.0),
             'paper_fig4_dsf': run(1.5)}
    estimate = {**truth, 'paper_fig4_dsf': run(2.5)}
    table, sentence = state_estimation.claims(truth, estimate, 0.05, 0.012)
    assert sentence.startswith('**On the estimate, 2 of the 3 claims come out as on the true '
                               'state.**')
    assert ('improve the transient (J and settling): does not hold on the estimate (holds on '
            'the true state)') in sentence
    assert "the mocap's 12 ms" in sentence
    assert rows(table)[3] == ['`paper_fig4_dsf`', '1.50', '2.50', '1.50', '2.50', 'yes', 'yes']
    _, same = state_estimation.claims(truth, truth, 0.05, 0.012)
    assert same.startswith('**On the estimate, 3 of the 3 claims come out as on the true')
