"""The reproduction page's computed sentences, fed numbers on both sides: each says what its
numbers say (the verdict words alone are test_verdicts.py's)."""

from __future__ import annotations

import numpy as np

from quad_ftc_ros.campaigns.sweeps import DelayCurve
from quad_ftc_ros.reports import fdi, paper, state_estimation

PASSIVE, ORACLE, EKF, MM = fdi.WAYS


def curve(state, costs, base):
    return DelayCurve(state, np.array([0.0, 0.1, 0.2]), np.array(costs, dtype=float), base)


def test_the_search_summary_says_where_table_i_is_the_optimum():
    same = paper._search_summary([curve('x', [3.0, 2.0, 2.5], 0.1)])
    assert 'equals Table I for: x.' in same and 'appears for: x.' in same
    differ = paper._search_summary([curve('x', [3.0, 2.5, 2.0], 0.1)])
    assert 'equals Table I for: none.' in differ and 'It differs for x (0.2 s against 0.1 s' \
        in differ and 'appears for: none.' in differ
    weak = paper._search_summary([curve('x', [2.0, 2.001, 2.0005], 0.1)])
    assert 'For x the cost varies by less than 0.5%' in weak


def test_the_envelope_summary_follows_the_rotors():
    plain = {1: 0.6, 2: 0.6, 3: 0.6, 4: 0.6}
    assert paper._envelope_summary({'paper_fig4_ftsmc': plain, 'paper_fig4_dsf': plain}) == \
        'With the Table I delays the envelope is the same on every rotor.'
    worse = paper._envelope_summary({'paper_fig4_ftsmc': plain,
                                     'paper_fig4_dsf': {**plain, 1: 0.65}})
    assert 'needs a stronger rotor (higher k) on rotor(s) 1: DSF buys' in worse
    better = paper._envelope_summary({'paper_fig4_ftsmc': plain,
                                      'paper_fig4_dsf': {**plain, 3: 0.55}})
    assert better == 'With the Table I delays the controller tolerates a weaker one on ' \
        'rotor(s) 3.'


def three_ways(estimated_dip: float, estimated_tracks: bool = True) -> dict:
    # (dip, peak, recovery, J, tracks, detection) by (scenario, way); mm keeps the whole gain
    return {key: value for name in fdi.FAULTY for key, value in (
        ((name, PASSIVE), (0.30, 5.0, 2.0, 10.0, True, float('nan'))),
        ((name, ORACLE), (0.10, 4.0, 1.0, 9.0, True, float('nan'))),
        ((name, EKF), (estimated_dip, 4.5, 1.5, 9.5, estimated_tracks, 0.03)),
        ((name, MM), (0.10, 4.0, 1.0, 9.0, True, 0.05)))}


def test_the_three_way_verdict_counts_the_gain_each_estimator_keeps():
    kept = fdi._three_way_verdict(three_ways(0.15))
    assert kept.startswith('**The active law on `ekf` keeps 75% or more of the oracle\'s')
    assert f'smaller dip in {len(fdi.FAULTY)} of {len(fdi.FAULTY)}' in kept
    assert 'it tracks wherever the oracle does: yes' in kept
    assert '**The active law on `mm` keeps 100% or more of the oracle\'s' in kept
    lost = fdi._three_way_verdict(three_ways(0.35, estimated_tracks=False))
    assert 'smaller dip in 0 of' in lost and 'wherever the oracle does: no' in lost
    assert f'`mm` keeps 100% or more of the oracle\'s gain in altitude dip over the passive ' \
        f'law, and has the smaller dip in {len(fdi.FAULTY)} of' in lost


def test_the_envelope_verdict_of_each_estimator():
    same = {1: 0.6, 2: 0.6, 3: 0.6, 4: 0.6}
    runs = three_ways(0.15)
    holds = fdi._envelope_verdict({PASSIVE: same, ORACLE: same, EKF: same, MM: same}, runs)
    assert holds.count(': yes.** Its envelope is the same or wider') == 2
    narrower = fdi._envelope_verdict({PASSIVE: same, ORACLE: same, EKF: {**same, 2: 0.7},
                                      MM: same}, runs)
    assert '`aftsmc` on `ekf` tracks wherever `aftsmc` on the oracle tracks, over the ' \
        'paper\'s faulty scenarios and the envelope sweep: no.** Its envelope is narrower ' \
        'for rotor(s) 2 (0.70 against 0.60).' in narrower
    assert '`aftsmc` on `mm` tracks wherever `aftsmc` on the oracle tracks, over the ' \
        'paper\'s faulty scenarios and the envelope sweep: yes.**' in narrower


def test_the_estimate_envelope_sentence():
    envelope = {1: 0.6, 2: 0.6, 3: 0.6, 4: 0.6}
    r = {'truth': envelope, 'estimate': envelope, 'bound': 0.5, 'ks': (1.0, 0.6)}
    assert 'the same as on the true state for every rotor' in state_estimation.envelopes_text(
        r)[1]
    _, narrower = state_estimation.envelopes_text({**r, 'estimate': {**envelope, 4: 0.65}})
    assert 'narrower for rotor(s) 4 (0.65 against 0.60)' in narrower


def test_detection_on_the_estimate_is_said_as_fast_or_slower():
    def runs(late: float) -> dict:
        return {(name, label): {'detection': 0.03 + (late if label == 'estimate' else 0.0),
                                'isolated': True, 'false_alarm': False, 'k_error': 0.01,
                                'tracks': True}
                for name in state_estimation.FDI_SCENARIOS
                for label in ('true state', 'estimate')}
    assert 'is as fast as on the true state' in state_estimation.fdi_on_estimates_text(
        runs(0.0))[1]
    assert 'at most 15 ms slower' in state_estimation.fdi_on_estimates_text(runs(0.015))[1]


def test_the_fault_kinds_sentence_names_what_neither_or_only_the_active_law_survives():
    from quad_ftc_ros.core.faults import Fault
    from quad_ftc_ros.evaluation.metrics import AxisMetrics, RunMetrics
    from quad_ftc_ros.reports import robustness

    axis = AxisMetrics(10.0, 1.0, 3.0, 1.0, 1.0, 0.01, 0.1)
    metrics = RunMetrics({a: axis for a in ('x', 'y', 'z', 'yaw')}, 20.0, 0.0, np.zeros(4))
    kinds = {'loe': Fault(rotor=1, k=0.75, start=2.0),
             'stuck for good': Fault(rotor=1, kind='stuck', thrust=1.5, start=2.0)}

    def flights(failing: dict) -> dict:
        return {'kinds': kinds, 'stuck': 'stuck for good', 'flights': [
            {'label': label, 'law': law, 'failures': failing.get((label, law), []),
             'kept': (law == 'aftsmc', True), 'metrics': metrics, 'cost': 1.0}
            for label in kinds for law in robustness.LAWS]}
    both = robustness._fault_kinds_text(flights({}))
    assert 'Both laws track through every kind.' in both
    assert 'Knowing the fault never decides tracking here.' in both
    assert 'the passive law keeps the altitude but not the heading' in both
    assert 'the active law, told of the stuck thrust, keeps the heading and the altitude' in both
    some = robustness._fault_kinds_text(flights({
        ('stuck for good', 'ftsmc'): ['yaw'], ('stuck for good', 'aftsmc'): ['yaw'],
        ('loe', 'ftsmc'): ['final error']}))
    assert 'Neither law tracks through: stuck for good' in some
    assert 'Only the active law tracks through: loe.' in some


def test_the_fdi_targets_met_follow_the_rows():
    def run(kind, level, detection, **figures):
        fault = {'rotor': 1, 'k': 0.7, 'start': 2.0, **({} if kind == 'loe' else {'kind': kind})}
        faults = [fault, {'rotor': 4, 'k': 0.8, 'start': 2.0}] if kind == 'pair' else [fault]
        return {'faults': faults, 'sensors': {'noise': {'x': 0.01 * level}}, 'faults.0.k': 0.7,
                'detection_time': detection, 'convergence_time': detection, 'isolated': 1.0,
                'false_alarm': False, 'late_release': 0.0, 'k_error': 0.01, 'nees': 1.0,
                **figures}
    rows = [run('loe', 1, 0.03), run('loe', 0, 0.05), run('intermittent', 1, 0.03),
            run('pair', 1, 0.03), run('loe', 2, 0.03, false_alarm=True)]
    healthy = [{'false_alarm': False, 'nees': 1.0, 'sensors': {'noise': {'x': 0.0}}}]

    def text(mc, well):
        campaigns = {'fdi_mc': {'size': len(mc), 'computed': len(mc), 'wall': 1.0,
                                'workers': 2, 'description': 'mc.', 'rows': mc},
                     'fdi_healthy': {'description': 'healthy.', 'rows': well}}
        return fdi.campaigns_text(campaigns, 0.12, (0.12, 2.79))
    assert '**6 of 6 targets met.**' in text(rows, healthy)
    assert 'the nees of k_hat (median 1.00 in the healthy runs) is inside its 95 % band' in \
        text(rows, healthy).lower()
    slow = [{**r, 'detection_time': 0.4, 'convergence_time': 0.4} if r['faults.0.k'] else r
            for r in rows]
    assert '**4 of 6 targets met.**' in text(slow, healthy)       # detection, convergence
    alarmed = [{**healthy[0], 'false_alarm': True, 'nees': 0.05}]
    assert '**4 of 6 targets met.**' in text(rows, alarmed)       # false alarms, NEES


def test_a_campaign_says_whether_its_rows_were_computed_now_or_resumed():
    from quad_ftc_ros.reports.tables import computed_phrase

    assert computed_phrase({'size': 800, 'computed': 800, 'wall': 253.04, 'workers': 2}) == (
        '800 computed in 253.0 s on 2 workers')
    assert computed_phrase({'size': 800, 'computed': 0, 'wall': 0.0, 'workers': 0}) == (
        'all 800 resumed from the rows of an earlier refresh')
