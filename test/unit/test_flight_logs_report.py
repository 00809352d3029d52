"""The section on PX4 flight logs: its verdicts computed from the numbers they state, each on
both sides."""

from __future__ import annotations

import pytest

from quad_ftc_ros.reports.flight_logs import (
    besides_text,
    floor_text,
    identified_text,
    onset_words,
    render_flight_logs,
    response_text,
    spin_words,
    targets_text,
    turn_words,
)

TARGETS = {'declared_by': 0.13, 'held_to': 0.15, 'k_window': [0.1, 0.15], 'k_max': 0.4,
           'hover_after': 2.0}


def run(false_alarms=0, held=True, k_hat=0.2, others=(), detection=0.02) -> dict:
    return {'false_alarms': false_alarms, 'first_false_alarm': float('nan'),
            'detection': detection, 'held': held, 'isolated': held and not others,
            'others': others, 'kind': 1, 'k_hat': k_hat, 'label_k': 0.0, 'motors': (1,)}


def logs(*runs) -> dict:
    return {f'log{i}.ulg': {'mm': r, 'ekf': run(false_alarms=3)} for i, r in enumerate(runs)}


def test_every_target_met_on_every_log_holds():
    text = targets_text(logs(run(), run()), TARGETS)
    assert text.count('**Holds**') == 4 and '(2 of 2 logs)' in text and 'at most 0.20' in text


@pytest.mark.parametrize('bad, line', [
    (run(false_alarms=1), 'last healthy sample: **Holds only in part** (1 of 2 logs)'),
    (run(held=False), 'held to 150 ms: **Holds only in part** (1 of 2)'),
    (run(k_hat=0.41), 'at most 0.4: **Holds only in part** (1 of 2; at most 0.41)'),
    (run(others=(2,)), 'to 150 ms: **Holds only in part** (1 of 2; declared besides: motor 2)'),
])
def test_a_target_missed_on_one_log_holds_only_in_part(bad, line):
    text = targets_text(logs(run(), bad), TARGETS)
    assert line in text and text.count('**Holds**') == 3, text


def test_a_target_missed_on_every_log_does_not_hold():
    assert '**Does not hold** (0 of 2; declared besides: motor 2, 4)' in targets_text(
        logs(run(others=(2,)), run(others=(4,))), TARGETS)


@pytest.mark.parametrize('fitted, verdict', [
    ([run(), run(others=(2,))], 'no better and no worse'),
    ([run(), run()], 'better'),
    ([run(k_hat=0.5), run(others=(2,))], 'worse'),
    ([run(k_hat=0.5), run()], 'better on one target and worse on the other'),
])
def test_whether_the_identified_vehicle_helps(fitted, verdict):
    text = identified_text([run(), run(others=(2,))], fitted, 0.4)
    assert f'**{verdict}**' in text, text


X450_SPINS = [-1.0, -1.0, 1.0, 1.0]      # motors 1 and 2 spin one way, 3 and 4 the other
STATE = {'position_rms': 0.003, 'velocity_rms': 0.016, 'attitude_rms': 0.0006,
         'position_peak': 0.01, 'attitude_peak': 0.002, 'warned': {'mocap_lost': 3}}


def test_the_section_renders_its_numbers():
    fit = {'name': 'thrust coefficient Ct', 'unit': 'N s^2', 'value': 1.47e-5, 'low': 1.44e-5,
           'high': 1.51e-5, 'given': 1.49e-5, 'residual': 0.6}
    r = {'scores': logs(run(), run(others=(2,))), 'seconds': {'log0.ulg': 4.2, 'log1.ulg': 5.1},
         'identified': {'log0.ulg': {'fits': [fit], 'lag_residuals': {'0': 0.9},
                                     'lag_pinned': True, 'lag': 0.0}},
         'identified_from': 'log0.ulg', 'on_identified': {'log0.ulg': run(), 'log1.ulg': run()},
         'targets': TARGETS, 'state': {'log': 'sil.ulg', 'rate': 250.0, 'stream': {
             'rate': 50.0, 'latency': 0.01, 'position_noise': 0.001, 'attitude_noise': 0.002,
             'seed': 0}, 'ekf': STATE, 'ekf2': {**STATE, 'position_rms': 0.03, 'warned': {}}},
         **responses(turn(0.0, 60.0), turn(0.6, 70.0)),
         'floor_off': {'log0.ulg': run(), 'log1.ulg': run()}, 'spins': X450_SPINS,
         'drag': {'file': 1.49e-7, 'identified': 6.4e-6}}
    page = render_flight_logs(r, set())
    assert '## On PX4 flight logs (RflyMAD)' in page
    assert 'at most 5.1 s on a 2-core machine (met: at most 10 s asked)' in page
    r['seconds']['log1.ulg'] = 10.2
    assert '(not met: at most 10 s asked)' in render_flight_logs(r, set())
    assert '| `log1.ulg` | `mm` | 0 | 20 | yes | 2 | loss of effectiveness | 0.20 (0.0) |' in page
    assert '1.47e-05 (1.44e-05-1.51e-05)' in page and '0 (yes)' in page
    assert 'stepped at 250 Hz' in page and '| `ekf` | 3.0 / 10.0 | 16.0 |' in page
    assert 'Its position error is 10.0x smaller than EKF2\'s, its attitude error as large' in page


RULES = {'onset_rate': 0.05, 'slope_span': 0.012, 'peak_span': 0.05, 'rate': 1000.0,
         'scenario': 'x450_hover', 'law': 'ftsmc', 'fails_at': 1.0, 'floor_window': [0.04, 0.14]}


def turn(k: float, peak: float, onset=-0.02, file=(15.0, 40.0), fitted=(20.0, 50.0),
         floor=0.05) -> dict:
    """A log's turn (label k, its peak) and the simulated ones (label k, k = 0); what its
    motor 2 at the PWM floor gave (the curve: 1.57 N)."""
    return {'label_k': k, 'onset': onset, 'peak': peak, 'peak_after': 0.03,
            'file': dict(zip(('label', 'total'), file)),
            'identified': dict(zip(('label', 'total'), fitted)),
            'floor': {'motors': (2,), 'samples': 7, 'made': 7.9 + floor, 'others': 7.9,
                      'floor': floor, 'curve': 1.57}}


def responses(*turns) -> dict:
    return {'responses': {f'log{i}.ulg': t for i, t in enumerate(turns)},
            'response_rules': RULES}


def test_the_response_table_states_its_numbers_and_its_rules():
    text = response_text(responses(turn(0.0, 60.0, file=(40.0, 40.0)), turn(0.6, 70.0)))
    assert '| `log1.ulg` | 0.6 | -20 | 70.0 | 15.0 | 40.0 | 20.0 | 50.0 |' in text, text
    assert 'leaves the hover by 0.05 rad/s' in text and 'slopes over 12 ms' in text
    assert 'within 50 ms' in text and 'stepped at 1000 Hz under `ftsmc`' in text


@pytest.mark.parametrize('peak, verdict', [
    (70.0, '**Holds** (1 of 1)'),            # nearer 40 than 15 (in ratio)
    (23.0, '**Does not hold** (0 of 1)'),    # 23/15 = 1.53 against 40/23 = 1.74: nearer 15
])
def test_whether_a_partial_label_turns_like_a_total_loss(peak, verdict):
    # the log of label 0 is not counted: its label is a total loss
    text = response_text(responses(turn(0.0, 10.0, file=(40.0, 40.0)), turn(0.6, peak,
                                                                            fitted=(15, 40))))
    assert f'on the vehicle file: {verdict}' in text, text
    assert f"on each log's identified vehicle: {verdict}" in text, text


def test_a_label_below_a_partial_loss_is_not_counted():
    text = response_text(responses(turn(0.09, 70.0), turn(0.1, 70.0)))
    assert 'on the vehicle file: **Holds** (1 of 1)' in text, text


@pytest.mark.parametrize('ratios, words', [
    ([0.5, 0.99], 'less hard than the logs (50%-99% of their peaks)'),
    ([1.01, 2.0], 'harder than the logs (101%-200% of their peaks)'),
    ([0.9, 1.1], 'as hard as the logs, either way (90%-110% of their peaks)'),
])
def test_how_hard_the_simulated_turn_is(ratios, words):
    assert turn_words(ratios) == words


@pytest.mark.parametrize('onsets, words', [
    ([-0.014, -0.046], 'the vehicle turns 14-46 ms before it'),
    ([0.002, 0.010], 'the vehicle turns 2-10 ms after it'),
    ([-0.030, 0.005], 'the vehicle turns from 30 ms before it to 5 ms after'),
])
def test_when_the_turn_begins_against_the_label(onsets, words):
    assert onset_words({f'log{i}': {'onset': t} for i, t in enumerate(onsets)}) == words


@pytest.mark.parametrize('floors, words', [
    ((0.05, 0.7), '**2 of 2** logs (0.05 to 0.70 N where the curve says 1.57): the vehicle '
                  "file's curve is wrong at its floor."),
    ((0.05, 0.8), '**1 of 2** logs (0.05 to 0.80 N where the curve says 1.57): the vehicle '
                  "file's curve holds at its floor on some logs."),      # 0.8 > 1.57 / 2
])
def test_whether_the_floor_motors_give_their_curve(floors, words):
    r = {**responses(*(turn(0.0, 60.0, floor=f) for f in floors)),
         'scores': logs(run(others=(2,)), run(others=(2,))),
         'floor_off': {'log0.ulg': run(), 'log1.ulg': run()}}
    text = floor_text(r)
    assert words in text, text
    assert '| `log1.ulg` | 2 | 7 |' in text and '40-140 ms after' in text


@pytest.mark.parametrize('others, off, words', [
    # declared besides motor 1 as flown, and with the floor's commands given as 0 N
    (((2,), (2, 4)), ((2,), (2,)), 'on 2 of 2 logs; given their commands as what they gave '
                                   '(0 N at the floor), it still declares them on 2 of 2: '
                                   'the floor is not why it declares them.'),
    (((2,), (2, 4)), ((), (4,)), 'still declares them on 0 of 2: the curve\'s floor is why it '
                                 'declared them.'),
    (((2,), (2,)), ((2,), ()), 'on 1 of 2: the curve\'s floor is why on some logs only.'),
    (((2,), ()), ((2,), ()), 'on 1 of 2 logs; given'),
    (((3,), ()), ((3,), ()), 'besides motor 1 on 0 of 2 logs.'),
])
def test_whether_mm_declares_the_motors_at_the_floor_and_because_of_it(others, off, words):
    r = {**responses(turn(0.0, 60.0), turn(0.0, 60.0)),
         'scores': logs(*(run(others=o) for o in others)),
         'floor_off': {f'log{i}.ulg': run(others=o) for i, o in enumerate(off)}}
    text = floor_text(r)
    assert words in text, text


@pytest.mark.parametrize('others, words', [
    (((2,), ()), 'only motors that spin as the labelled one'),
    (((3,), (4,)), 'only motors that spin the other way'),
    (((2, 3), ()), '1 motor that spins as the labelled one and 1 motor that spins the other '
                   'way'),
    (((2, 3), (2, 4)), '2 motors that spin as the labelled one and 2 motors that spin the '
                       'other way'),
    (((), ()), 'no motor besides the labelled one'),
])
def test_which_way_the_motors_declared_besides_spin(others, words):
    runs = [{**run(others=o), 'motors': (1,)} for o in others]
    assert spin_words(runs, X450_SPINS) == words


@pytest.mark.parametrize('fitted, turns', [((3,), True), ((2,), False)])
def test_whether_the_motors_declared_besides_turn_with_the_drag(fitted, turns):
    r = {'scores': logs(run(others=(2,))), 'on_identified': {'log0.ulg': run(others=fitted)},
         'spins': X450_SPINS, 'drag': {'file': 1.49e-7, 'identified': 6.4e-6}}
    text = besides_text(r)
    assert ('turns with the yaw its model expects' in text) == turns, text
    assert 'on the vehicle file (rotor drag Cm 1.49e-07), only motors that spin as' in text
