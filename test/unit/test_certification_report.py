"""The certification section follows its numbers: the false-alarm bound, each target on the
side it is met and the side it is not, the kinds read from a campaign's rows, and the verdict
that counts the targets met."""

from __future__ import annotations

import json
import math

import pytest

from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.reports.certification import (
    alarm_bound,
    CERTIFY,
    figures,
    grouped,
    holds_verdict,
    INERTIA,
    inertia_rows,
    inertia_scale,
    inertia_verdict,
    isolation_by_heading,
    kind,
    law_rows,
    outcome,
    render_certification,
    runs_count,
    settings_said,
    stated_rate,
    stated_rate_text,
    stuck_case_text,
    stuck_sentence,
    targets,
    why_lost,
)

CONFIG = load_model_config()
CASE = {'passive FT-SMC': {'hold': 0.7}, 'active FT-SMC, oracle': {'hold': 5.0},
        'active FT-SMC on `mm`': {'hold': 0.7, 'declared': math.nan, 'thrust': math.nan,
                                  'released': math.nan, 'changes': 0}}


def test_the_bound_on_false_alarms_is_clopper_pearson_one_sided():
    assert alarm_bound(0, 300) == pytest.approx(1.0 - 0.05 ** (1 / 300))      # 0.99 %
    assert alarm_bound(0, 300) <= 0.01 < alarm_bound(0, 290) and alarm_bound(1, 320) > 0.01
    assert alarm_bound(5, 5) == 1.0 and math.isnan(alarm_bound(0, 0))


def row(**changes) -> dict:
    base = {'detection_time': 0.05, 'kind_time': 0.1, 'isolated': 1.0, 'isolated_all': 1.0,
            'false_alarm': 0.0, 'false_alarm_time': math.inf, 'k_error': 0.01,
            'parts': math.nan, 'parts_ok': math.nan, 'tracks': True, 'status': 'ok'}
    return {**base, **changes}


def good_groups(runs: int = 320) -> dict:
    groups = {}
    for level in range(5):
        groups['healthy', level] = figures([row(detection_time=math.nan, isolated=math.nan,
                                                isolated_all=math.nan)] * runs)
        groups['loe', level] = figures([row()] * 20)
        groups['stuck above hover', level] = figures([row()] * 20)
        groups['two rotors', level] = figures([row()] * 20)
        groups['intermittent', level] = figures([row(parts=6.0, parts_ok=6.0)] * 20)
    return {'groups': groups, 'all': groups}


def met(groups: dict, heavy=(6, 0)) -> dict[str, bool]:
    return {name: ok for name, _, _, ok in targets(groups, 'mm', list(heavy))}


def test_every_target_is_met_on_good_figures_and_each_fails_on_its_own_miss():
    assert all(met(good_groups()).values())
    checks = [
        (lambda g: g.__setitem__(('healthy', 3), figures([row(false_alarm=1.0)] + [
            row()] * 319)), 'healthy, mass'),
        (lambda g: g.__setitem__(('healthy', 0), figures([row(
            false_alarm=1.0, false_alarm_time=1.5)] + [row()] * 999)), 'after'),
        (lambda g: g.__setitem__(('loe', 1), figures([row(detection_time=0.12)] * 20)),
         'detection median'),
        (lambda g: g.__setitem__(('loe', 2), figures([row(detection_time=0.31)] * 2 + [
            row()] * 18)), 'detection median'),
        (lambda g: g.__setitem__(('loe', 4), figures([row(isolated=0.0)] * 3 + [
            row()] * 17)), 'isolation'),
        (lambda g: g.__setitem__(('loe', 2), figures([row(k_error=0.09)] * 20)), 'k_hat RMS'),
        (lambda g: g.__setitem__(('stuck above hover', 0), figures([row(kind_time=0.45)] * 2
                                                                   + [row()] * 18)),
         'the right kind'),
        (lambda g: g.__setitem__(('two rotors', 1), figures([row(isolated_all=0.0)] * 3 + [
            row()] * 17)), 'both isolated'),
        (lambda g: g.__setitem__(('intermittent', 0), figures([row(parts=6.0, parts_ok=5.0)]
                                                              * 20)), 'intermittent')]
    for spoil, name in checks:
        groups = good_groups()
        spoil(groups['groups'])
        failed = [target for target, ok in met(groups).items() if not ok]
        assert len(failed) == 1 and name in failed[0], (name, failed)
    # the loose sides: 1 in 320 alarms is over the bound, 0 in 320 under it; at noise 3-4
    # 90 % isolation is enough
    groups = good_groups()
    groups['groups']['loe', 4] = figures([row(isolated=0.0)] * 2 + [row()] * 18)
    assert all(met(groups).values())
    assert not met(good_groups(), heavy=(6, 1))[
        'healthy, noise-free, 15% heavier: runs with a declaration']
    # a stuck rotor is judged on all its runs, the others on the held ones only
    groups = good_groups()
    groups['groups'] = {key: g for key, g in groups['groups'].items()
                        if not key[0].startswith('stuck')}
    groups['all'] = {**groups['all'], ('loe', 1): figures([row(detection_time=0.2)] * 20)}
    assert all(met(groups).values())
    groups['all'][('stuck above hover', 1)] = figures([row(kind_time=0.5)] * 20)
    assert [name for name, ok in met(groups).items() if not ok] == [
        'stuck above hover + 0.3 N: the right kind within 400 ms']


def test_a_rows_kind_is_its_faults_or_its_campaigns():
    hover = CONFIG.vehicle.mass * CONFIG.vehicle.gravity / 4.0
    assert kind({}, 'fdi_certify_healthy', CONFIG) == 'healthy'
    assert kind({'faults': json.dumps([{'rotor': 1, 'k': 1.0, 'start': 2.0}])}, 'fdi_tune',
                CONFIG) == 'healthy'
    assert kind({'faults': [{'rotor': 1, 'k': 0.7, 'start': 2.0}, {'rotor': 4, 'k': 0.7}]},
                'fdi_certify', CONFIG) == 'two rotors'
    assert kind({'faults': [{'rotor': 1, 'kind': 'ramp', 'k': 0.7}]}, 'fdi_certify',
                CONFIG) == 'ramp'
    stuck = {'faults.0.thrust': hover + 0.35}
    assert kind(stuck, 'fdi_certify_stuck', CONFIG) == 'stuck above hover'
    assert kind({'faults.0.thrust': hover - 0.35}, 'fdi_certify_stuck',
                CONFIG) == 'stuck below hover'
    # against the run's own plant: 20 % heavier, the same thrust is near its hover
    assert kind({**stuck, 'plant.mass': 1.2 * CONFIG.vehicle.mass}, 'fdi_certify_stuck',
                CONFIG) == 'stuck near hover'


def test_the_verdict_counts_the_targets_met_and_names_the_missed():
    def campaign(groups: dict, wall: float = 100.0) -> dict:
        return {'size': 10, 'computed': 10, 'wall': wall, 'workers': 2, 'steps': 1000,
                'groups': groups, 'held': groups}
    good = good_groups()['groups']
    poor = {**good, ('loe', 1): figures([row(detection_time=0.2)] * 20)}
    by = {'mm': campaign(good), 'ekf': campaign(poor), 'oracle': campaign(good)}
    campaigns = {name: {'description': 'd.', 'size': 10, 'by': by} for name in CERTIFY}
    campaigns['fdi_tune'] = {'description': 'd.', 'size': 10, 'by': by}
    text = render_certification({'campaigns': campaigns, 'heavier': {'mm': [6, 0],
                                                                     'ekf': [6, 6]},
                                 'laws': {}, 'stuck_case': CASE,
                                 'inertias': inertias({'1.000': 1.0}),
                                 'stated': {'false_alarm_rate': 1e-3, 'tested': 4.5,
                                            'isolation_lead': 0.5, 'isolation_blocks': 4,
                                            'angular_error': 0.05, 'coupling_error': 0.3}},
                                 set())
    assert '`mm` meets 9 of 9 targets and `ekf` 7.**' in text
    assert 'Not met by `mm`' not in text
    assert 'took 5.0 min on 2 workers, within the 10 min asked' in text
    by['mm'] = campaign(poor, wall=250.0)      # three files: 12.5 min
    text = render_certification({'campaigns': campaigns, 'heavier': {'mm': [6, 0],
                                                                     'ekf': [6, 6]},
                                 'laws': {}, 'stuck_case': CASE,
                                 'inertias': inertias({'1.000': 1.0}),
                                 'stated': {'false_alarm_rate': 1e-3, 'tested': 4.5,
                                            'isolation_lead': 0.5, 'isolation_blocks': 4,
                                            'angular_error': 0.05, 'coupling_error': 0.3}},
                                 set())
    assert '`mm` meets 8 of 9 targets' in text and 'Not met by `mm`: loss k <= 0.8' in text
    assert 'took 12.5 min on 2 workers, over the 10 min asked' in text


def test_a_run_is_held_where_the_same_run_on_the_oracle_holds_the_vehicle():
    faults = [{'rotor': 1, 'k': 0.6, 'start': 2.0}]
    kept_runs = {'status': 'ok', 'max_tilt_deg': 44.0, 'altitude_dip': 0.5,
                 'final_error_x': -1.0, 'final_error_y': 0.3}
    spoiled = [{'status': 'diverged'}, {'max_tilt_deg': 46.0}, {'altitude_dip': 0.6},
               {'final_error_x': 1.1}, {'final_error_y': -1.1}]
    told = [{'run_id': 'c0r0', **kept_runs}] + [
        {'run_id': f'c0r{i + 1}', **kept_runs, **change} for i, change in enumerate(spoiled)]
    rows = [{'run_id': r['run_id'], 'faults': faults, 'sensors': {}} for r in told]
    groups, kept = grouped(rows, told, 'fdi_certify', CONFIG)
    assert len(groups['loe', 0]) == 6
    assert [r['run_id'] for r in kept['loe', 0]] == ['c0r0']


def test_the_isolation_misses_are_placed_by_the_heading_on_both_sides():
    # noise 0: every miss where the heading cannot be held; the `yes` runs all isolated
    spun = [row(recoverable='yes')] * 90 + [row(recoverable='without_yaw')] * 8 + [
        row(recoverable='without_yaw', isolated=0.0)] * 2
    by = {'groups': {('loe', 0): figures(spun), ('healthy', 0): figures([row()] * 5)}}
    assert figures(spun)['labels'] == {'yes': {'runs': 90, 'isolated': 1.0},
                                       'without_yaw': {'runs': 10, 'isolated': 0.8}}
    text = isolation_by_heading(by, 'mm')
    assert text.startswith("Of `mm`'s 2 held loss runs not isolated, 2 could not hover "
                           'holding the heading and 0 could; where the heading could be held '
                           'it meets the isolation target at every noise level.'), text
    # two misses among 90 `yes` runs at noise 1: 97.8 %, under the 98 %
    by['groups']['loe', 1] = figures([row(recoverable='yes')] * 88 + [
        row(recoverable='yes', isolated=0.0)] * 2)
    text = isolation_by_heading(by, 'mm')
    assert '4 held loss runs not isolated, 2 could not hover holding the heading and 2 ' \
           'could' in text
    assert text.endswith('it still misses the isolation target at noise 1 (97.8% of 90).'), text
    # at noise 3 a `yes` share of 90 % is enough
    by['groups']['loe', 1] = figures([row(recoverable='yes')] * 90)
    by['groups']['loe', 3] = figures([row(recoverable='yes')] * 9 + [
        row(recoverable='yes', isolated=0.0)])
    assert isolation_by_heading(by, 'mm').endswith('at every noise level.')
    # with no run that could hold the heading, nothing is said to be met there
    spun_only = {'groups': {('loe', 0): figures([row(recoverable='without_yaw')] * 5)}}
    assert isolation_by_heading(spun_only, 'mm').endswith('none of them could hold the heading.')


def test_the_stuck_sentence_counts_the_labels():
    by = {'all': {('stuck above hover', 0): figures([row(recoverable='without_yaw')] * 3),
                  ('stuck near hover', 1): figures([row(recoverable='yes')]
                                                   + [row(recoverable='no')] * 2),
                  ('loe', 0): figures([row(recoverable='yes')] * 7)}}
    assert stuck_sentence(by) == ('A stuck rotor is judged on all its runs, within 400 ms of '
                                  'its onset: of its 6 runs 1 could hover holding the '
                                  'heading, 3 only with it turning and 2 not at all.')


def test_what_a_law_did_with_each_label_and_the_verdict_on_both_sides():
    def run(hold, tracks=False):
        return {'hold_time': hold, 'tracks': tracks}
    spun = outcome([run(math.inf)] * 3 + [run(0.5), run(1.5)])
    assert spun == {'runs': 5, 'tracks': 0.0, 'held': 0.6, 'leaves_after': 1.0}
    assert math.isnan(outcome([run(math.inf, True)])['leaves_after'])
    edge = outcome([run(5.0), run(4.99)])            # held 5 s after the onset, or not
    assert edge['held'] == 0.5 and edge['leaves_after'] == 4.99
    laws = {'passive FT-SMC': {'yes': outcome([run(0.2)] * 4), 'without_yaw': outcome(
                [run(0.4)] * 5)},
            'active FT-SMC, oracle': {'yes': outcome([run(math.inf, True)] * 4),
                                      'without_yaw': outcome([run(math.inf)] * 5)},
            'active FT-SMC on `mm`': {'yes': outcome([run(math.inf, True)] * 3 + [run(0.1)]),
                                      'without_yaw': spun}}
    assert law_rows(laws)[2] == ['active FT-SMC on `mm`', '75% of 4',
                                 '60% of 5; the others leave after 1.00 s', '-']
    assert law_rows(laws)[1][2] == '100% of 5'
    text = holds_verdict(laws)
    assert text.startswith('**Over the 5 faulty runs that could hover only with the heading '
                           'turning, the active FT-SMC on `mm` holds 60% for 5 s (meeting '
                           'the 50% asked)**'), text
    assert text.endswith('it holds 100%, the passive law 0%.')
    laws['active FT-SMC on `mm`']['without_yaw'] = outcome([run(math.inf)] * 2 + [run(1.0)] * 3)
    assert '40% for 5 s (short of the 50% asked)' in holds_verdict(laws)
    laws['active FT-SMC on `mm`'].pop('without_yaw')
    assert holds_verdict(laws) == 'No faulty run could hover only with the heading turning.'


def test_the_stuck_case_against_its_target_on_both_sides():
    case = {'passive FT-SMC': {'hold': 0.7}, 'active FT-SMC, oracle': {'hold': 5.0},
            'active FT-SMC on `mm`': {'hold': 4.5, 'declared': 0.045, 'thrust': 2.05,
                                      'released': math.nan, 'changes': 1}}
    text = stuck_case_text(case)
    assert ('passive FT-SMC 0.70 s, active FT-SMC, oracle 5.00 s, active FT-SMC on `mm` '
            '4.50 s. The active law on `mm` meets the target') in text, text
    assert ('`mm` declares the rotor stuck 45 ms after the onset, at 2.05 N, and holds that to '
            'the end; its decisions change 1 time after') in text
    case['active FT-SMC on `mm`']['changes'] = 19
    assert 'its decisions change 19 times after' in stuck_case_text(case)
    case['active FT-SMC on `mm`']['changes'] = 1
    for hold in (4.4, 1.39):        # under 90 % of the oracle's; twice the passive but < 1.5 s
        case['active FT-SMC on `mm`']['hold'] = hold
        assert 'does not meet the target' in stuck_case_text(case), hold
    case['passive FT-SMC']['hold'] = 2.3     # 4.5 s is under twice 2.3 s
    case['active FT-SMC on `mm`'].update(hold=4.5, released=0.345)
    text = stuck_case_text(case)
    assert 'does not meet the target' in text and 'releases it 345 ms after the onset' in text
    case['active FT-SMC on `mm`']['declared'] = math.nan
    assert '`mm` never declares rotor 4 stuck.' in stuck_case_text(case)


def test_why_the_active_law_on_mm_lost_a_run_is_said_by_what_mm_declared():
    def run(run_id, hold, isolated=1.0, misclassified=0.0):
        return {'campaign': 'fdi_certify', 'run_id': run_id, 'hold_time': hold,
                'isolated': isolated, 'misclassified': misclassified, 'tracks': False}
    rows = [run(0, math.inf), run(1, 0.5, isolated=0.0), run(2, 0.6, misclassified=1.0),
            run(3, 0.7), run(4, 0.8), run(5, 0.9, isolated=math.nan)]
    told = {('fdi_certify', i) for i in (0, 1, 2, 3, 5)}       # the oracle lost run 4
    why = why_lost(rows, told)
    assert why == {'lost': 5, 'told_held': 4, 'not_isolated': 2, 'wrong_kind': 1, 'found': 1}
    assert why_lost(rows, {('fdi_certify_stuck', 1)})['told_held'] == 0   # another campaign
    laws = {'passive FT-SMC': {'without_yaw': outcome([run(0, 0.4)])},
            'active FT-SMC, oracle': {'without_yaw': outcome([run(0, math.inf)])},
            'active FT-SMC on `mm`': {'without_yaw': {**outcome(rows), 'why': why}}}
    text = holds_verdict(laws)
    assert text.endswith('Of the 5 it does not hold, the oracle holds 4: in 2 of those `mm` '
                         'did not isolate the faulty rotor (never declared it, or declared a '
                         'healthy one beside it), in 1 it gave the right rotor the wrong kind, '
                         'and in 1 it found rotor and kind and the law lost the vehicle all '
                         'the same.'), text
    laws['active FT-SMC on `mm`']['without_yaw']['why'] = why_lost(rows, set())
    assert holds_verdict(laws).endswith('Of the 5 it does not hold, the oracle holds 0.')
    laws['active FT-SMC on `mm`']['without_yaw']['why'] = why_lost(rows[:1], told)
    assert holds_verdict(laws).endswith('the passive law 0%.')       # none lost: nothing more


def test_a_count_of_runs_is_said_in_the_singular_only_for_one():
    assert [runs_count(n) for n in (0, 1, 2, 35)] == ['0 runs', '1 run', '2 runs', '35 runs']


def inertias(isolated: dict, spinning: float = 0.5) -> dict:
    """fdi_inertia's figures with 20 held loss runs per share, of which the share
    ``isolated[share]`` isolated (the not isolated with a healthy rotor declared), 8 of them
    without_yaw runs isolated ``spinning`` of the time where the share misses."""
    def group(share: float) -> dict:
        done = round(20 * share)
        group = figures([row(isolated=1.0)] * done
                        + [row(isolated=0.0, false_alarm=1.0)] * (20 - done))
        group['labels'] = {'yes': {'runs': 12, 'isolated': 1.0},
                           'without_yaw': {'runs': 8, 'isolated': 1.0 if share >= 1.0
                                           else spinning}}
        return group
    cells = {scale: group(share) for scale, share in isolated.items()}
    return {'description': 'd.', 'size': 20 * len(cells),
            'by': {'mm': cells, 'ekf': {scale: group(0.75) for scale in cells}}}


def test_the_inertia_verdict_says_from_which_share_up_isolation_meets_the_target():
    # every share meets 98 %: said as such
    text = inertia_verdict(inertias({'0.800': 1.0, '1.000': 1.0, '1.200': 1.0}))
    assert text.startswith('**`mm` isolates at least 98% of the held loss runs at every share '
                           "of the model's inertias, 0.80 to 1.20**"), text
    # the lowest share misses (19 of 20: 95 %): the target is met from the next share up
    text = inertia_verdict(inertias({'0.800': 0.95, '1.000': 1.0, '1.200': 1.0}))
    assert ("where the plant's inertias are 1.00 of the model's or more** (at least 100.0%), "
            'and fewer where they are smaller: 95.0% at 0.80 (50.0% of the runs that could '
            'hover only with the heading turning); of the 1 runs not isolated there, 1 had a '
            'healthy rotor declared.') in text, text
    # a miss above a share that meets it: met only from above the miss
    text = inertia_verdict(inertias({'0.800': 1.0, '1.000': 0.95, '1.200': 1.0}))
    assert "inertias are 1.20 of the model's or more" in text, text
    # the highest share misses: met nowhere
    text = inertia_verdict(inertias({'0.800': 1.0, '1.000': 1.0, '1.200': 0.95}))
    assert text.startswith('**`mm` isolates fewer than 98% of the held loss runs at 1.20 of '
                           "the model's inertias already**"), text
    # exactly at the target meets it; a tenth of a percent below it does not
    at = inertias({'0.800': 1.0})
    at['by']['mm']['0.800']['isolated'] = 0.98
    assert 'at every share' in inertia_verdict(at)
    at['by']['mm']['0.800']['isolated'] = 0.979
    assert 'fewer than 98%' in inertia_verdict(at)


def test_the_inertia_table_gives_each_share_with_mm_by_label_and_ekf_beside():
    table = inertias({'0.800': 0.95, '1.000': 1.0})
    del table['by']['ekf']['1.000']
    assert inertia_rows(table) == [
        ['0.80', '20', '95.0%', '100.0% of 12', '50.0% of 8', '75.0%'],
        ['1.00', '20', '100.0%', '100.0% of 12', '100.0% of 8', '-']]


def test_the_inertia_campaign_scales_the_three_inertias_together_at_noise_0():
    campaign = load_campaign(INERTIA)
    shares = set()
    for run in campaign.runs():
        scenario = campaign.scenario(run)
        plant, model = dict(scenario.plant), CONFIG.vehicle
        share = plant['inertia_z'] / model.inertia_z
        assert plant['inertia_x'] / model.inertia_x == pytest.approx(share)
        assert plant['inertia_y'] / model.inertia_y == pytest.approx(share)
        assert inertia_scale({'plant': json.dumps(plant)}, CONFIG) == round(share, 3)
        assert not scenario.sensors.noise.any()
        shares.add(round(share, 3))
    assert sorted(shares) == [0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2]
    assert campaign.size == 540
    # its own seeds: none of the certification's or the tuning's
    seeds = {load_campaign(name).seed for name in ('fdi_tune', *CERTIFY)}
    assert campaign.seed not in seeds


def test_the_inertia_runs_are_grouped_by_share_over_the_runs_the_oracle_holds(monkeypatch):
    import pyarrow as pa

    from quad_ftc_ros.reports import certification

    def flown(run_id: int, share: float, **changes) -> dict:
        plant = {'inertia_z': share * CONFIG.vehicle.inertia_z, 'mass': CONFIG.vehicle.mass}
        return row(**{'run_id': run_id, 'plant': json.dumps(plant), 'recoverable': 'yes',
                      'max_tilt_deg': 5.0, 'altitude_dip': 0.1, 'final_error_x': 0.0,
                      'final_error_y': 0.0, **changes})
    tables = {   # run 2's vehicle the oracle loses: not judged; run 3 not isolated by mm
        'oracle': [flown(1, 0.8), flown(2, 0.8, max_tilt_deg=90.0), flown(3, 1.2)],
        'mm': [flown(1, 0.8), flown(2, 0.8, isolated=0.0), flown(3, 1.2, isolated=0.0)],
        'ekf': [flown(1, 0.8, isolated=0.0), flown(2, 0.8), flown(3, 1.2)]}

    def completed(campaign, out, config):
        assert campaign.fixed['estimator'] in out.name        # its own folder
        return pa.Table.from_pylist(tables[campaign.fixed['estimator']]), {}
    monkeypatch.setattr(certification.engine, 'completed', completed)
    got = certification.inertia_isolation(certification.Path('/nonexistent'), CONFIG)
    assert got['size'] == 540
    assert {scale: (g['runs'], g['isolated']) for scale, g in got['by']['mm'].items()} == {
        '0.800': (1, 1.0), '1.200': (1, 0.0)}
    assert got['by']['ekf']['0.800']['isolated'] == 0.0


def test_the_stated_false_alarm_rate_is_held_to_the_runs_it_predicts_on_both_sides():
    def healthy(alarms: list[int]) -> dict:
        return {'groups': {('healthy', at): {'runs': 320, 'alarms': n}
                           for at, n in enumerate(alarms)}}
    stated = {'false_alarm_rate': 1e-3, 'tested': 4.5}
    # 320 runs of 4.5 s at 1e-3 / s: 320 (1 - exp(-0.0045)) = 1.44 runs with an alarm expected
    text = stated_rate_text(healthy([1, 0]), stated)
    assert '0: 1 of 320 (1.4 expected), 1: 0 of 320 (1.4 expected)' in text, text
    assert '**At every noise level `mm` had no more runs with a false alarm than its' in text
    # exp(-1e-3 x 4.5 x 300) = 26 %; -ln 0.9 / (300 x 4.5) = 7.8e-05 / s, 1e-3 is 13 times it
    assert 'with probability 26%' in text and 'set for 7.8e-05 per second at most' in text
    assert 'the stated rate is 13 times that' in text
    text = stated_rate_text(healthy([1, 2, 0, 3]), stated)
    assert ('**`mm` had more runs with a false alarm than its stated rate predicts at noise '
            'level 1, 3**') in text, text


def test_the_stated_rate_is_the_certified_mm_s_and_a_run_s_time_after_the_warm_up():
    from quad_ftc_ros.core.params import config_dir, load_yaml
    settings = load_yaml(config_dir() / 'estimators' / 'mm.yaml')
    healthy = load_yaml(config_dir() / 'campaigns' / f'{CERTIFY[1]}.yaml')
    assert stated_rate() == {'false_alarm_rate': settings['false_alarm_rate'],
                             'tested': healthy['set']['duration'] - settings['warmup'],
                             'isolation_lead': settings['isolation_lead'],
                             'isolation_blocks': settings['isolation_blocks'],
                             'angular_error': settings['angular_error'],
                             'coupling_error': settings['coupling_error']}


def test_the_page_says_where_mm_s_isolation_was_chosen_on_both_sides():
    led = settings_said({'isolation_lead': 0.5, 'isolation_blocks': 4, 'angular_error': 0.05,
                         'coupling_error': 0.3})
    assert ('its isolation over several blocks (`isolation_lead` 0.5, `isolation_blocks` 4) '
            'on `fdi_tune` itself') in led, led
    off = settings_said({'isolation_lead': 0.0, 'isolation_blocks': 4, 'angular_error': 0.0,
                         'coupling_error': 0.0})
    assert 'its isolation the best fit of the first block that rejects healthy' in off, off
    assert 'fdi_tune` itself' not in off and 'isolation_blocks' not in off
    assert 'its gain on the angular accelerations' not in off and 'no gain' in off


def test_the_page_says_where_mm_s_angular_error_was_chosen_on_both_sides():
    fitted = settings_said({'isolation_lead': 0.5, 'isolation_blocks': 4,
                            'angular_error': 0.05, 'coupling_error': 0.3})
    assert ('its gain on the angular accelerations (`angular_error` 0.05) on '
            '`fdi_tune_inertia`') in fitted, fitted
    none = settings_said({'isolation_lead': 0.5, 'isolation_blocks': 4, 'angular_error': 0.0,
                          'coupling_error': 0.0})
    assert 'no gain on the angular accelerations (`angular_error` 0)' in none, none
    assert 'fdi_tune_inertia` (loss' not in none


def test_the_page_says_where_mm_s_coupling_error_was_chosen_on_both_sides():
    fitted = settings_said({'isolation_lead': 0.5, 'isolation_blocks': 4,
                            'angular_error': 0.05, 'coupling_error': 0.3})
    assert ('its correction of the inertias\' coupling (`coupling_error` 0.3) on '
            '`fdi_tune_inertia` too') in fitted, fitted
    none = settings_said({'isolation_lead': 0.5, 'isolation_blocks': 4,
                          'angular_error': 0.05, 'coupling_error': 0.0})
    assert 'no correction of the inertias\' coupling (`coupling_error` 0)' in none, none
    assert '`fdi_tune_inertia` too' not in none
    try:
        settings_said({'isolation_lead': 0.5, 'isolation_blocks': 4, 'angular_error': 0.05})
    except KeyError as missing:
        assert 'coupling_error' in str(missing)
    else:
        raise AssertionError('a settings record without coupling_error was read as 0')
