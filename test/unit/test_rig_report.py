"""The rig campaign's subsection: its campaign and twin pair every run, its figures pair the
two campaigns' rows by run id, and its verdict and sentences follow the numbers on both sides."""

from __future__ import annotations

import math

import pytest

from quad_ftc_ros.reports.rig import (
    CAMPAIGN,
    cell_figures,
    CELLS,
    fault_label,
    keeps_the_true_states_tracking,
    load_campaign,
    on_the_true_state,
    render_rig,
)


def test_the_campaign_and_its_true_state_twin_fly_the_same_draws():
    campaign = load_campaign(CAMPAIGN)
    twin = on_the_true_state(campaign)
    assert campaign.size == twin.size >= 1000
    for run, twin_run in list(zip(campaign.runs(), twin.runs()))[::97]:
        assert run.run_id == twin_run.run_id
        estimated, truth = campaign.scenario(run), twin.scenario(twin_run)
        assert estimated.state_estimator.name == 'ekf' and truth.state_estimator is None
        assert (estimated.seed, estimated.faults, estimated.suite) == (
            truth.seed, truth.faults, truth.suite)
    assert [fault_label(f) for f in campaign.grid[CELLS]] == [
        'none', 'mocap outage 1 s', 'mocap frozen 1 s', 'IMU frozen 200 ms',
        'accelerometer z bias step 1 m/s^2']
    assert fault_label([{'sensor': 'mocap', 'kind': 'outage', 'start': 1.0}]) == \
        'mocap outage for good'


def columns(tracks: list[bool], ids: list[str]) -> dict:
    n = len(ids)
    return {'run_id': ids, 'tracks': tracks, 'status': ['ok'] * (n - 1) + ['error'],
            'est_position_rms': [0.001 * (i + 1) for i in range(n)],
            'est_attitude_rms': [0.002] * n, 'stale_time': [0.0] * (n - 1) + [0.25]}


def test_the_figures_pair_the_runs_by_id_cell_by_cell():
    ids = ['c0r0', 'c0r1', 'c1r0', 'c1r1']
    estimated = columns([True, False, False, True], ids)
    truth = columns([True, True, True, False], ids[::-1])      # truth: c1r1 F, c1r0 T, ...
    truth['tracks'] = [False, True, True, True]                  # c1r1, c1r0, c0r1, c0r0
    first, second = cell_figures(estimated, truth, 2)
    assert (first['runs'], first['lost'], first['gained']) == (2, 1, 0)
    assert (second['lost'], second['gained'], second['errors']) == (1, 1, 1)
    assert first['tracks'] == 0.5 and first['truth_tracks'] == 1.0
    assert math.isclose(first['position_median'], 0.0015)
    assert second['stale_max'] == 0.25 and second['stale_median'] == 0.125


def page(lost: list[int], computed: int = 1000) -> dict:
    cell = {'runs': 200, 'errors': 0, 'tracks': 0.9, 'truth_tracks': 0.95, 'gained': 0,
            'position_median': 0.001, 'position_p95': 0.002, 'attitude_median': 0.003,
            'stale_median': 0.0, 'stale_max': 0.1}
    about = {'size': 1000, 'computed': computed, 'wall': 100.0, 'workers': 2}
    return {'description': 'D.', 'draws': 200, 'seed': 1, 'results_root': 'bags/x',
            'labels': ['none', 'IMU frozen 50 ms'],
            'cells': [{**cell, 'lost': n} for n in lost],
            'estimated': {**about, 'wall': 300.0}, 'true_state': about}


@pytest.mark.parametrize('lost, verdict, where', [
    ([0, 0], 'Holds', 'nowhere'),
    ([0, 3], 'Holds only in part', 'IMU frozen 50 ms: 3 of 200'),
    ([1, 3], 'Does not hold', 'none: 1 of 200; IMU frozen 50 ms: 3 of 200')])
def test_the_verdict_is_the_cells_that_lose_no_vehicle_the_true_state_keeps(lost, verdict,
                                                                            where):
    r = page(lost)
    assert keeps_the_true_states_tracking(r) == verdict
    text = render_rig(r, set())
    assert f'does: {verdict}**' in text and f'the true state keeps: {where};' in text


def test_resumed_rows_are_said_to_be_resumed():
    assert '1000 computed in 300.0 s on 2 workers' in render_rig(page([0, 0]), set())
    assert 'all 1000 resumed from the rows' in render_rig(page([0, 0], computed=0), set())
