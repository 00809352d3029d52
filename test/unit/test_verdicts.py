"""Every verdict of docs/REPRODUCTION.md flips with its numbers: each fed on both sides."""

from __future__ import annotations

import math

from quad_ftc_ros.reports import verdicts

MASS = (-60, -30, 0, 30, 60)
INERTIA = (-75, 0, 300)


def test_claim_1_tracking_under_the_fault():
    assert verdicts.tracking_claim(4.1, [0.01, 0.02], 0.05) == 'Holds'
    assert verdicts.tracking_claim(4.1, [0.01, 0.06], 0.05) == 'Does not hold'
    assert verdicts.tracking_claim(math.inf, [0.01, 0.02], 0.05) == 'Does not hold'


def test_claim_2_delays_degrade():
    assert verdicts.delay_claim(10.0, 12.0, 0.03) == \
        'Holds for delays beyond Table I; not for every delay'
    assert verdicts.delay_claim(10.0, 9.0, 0.0) == \
        'Does not hold for delays beyond Table I; and for any delay'


def test_claim_3_dsf_improves_and_its_price():
    args = dict(cost_dsf=9.0, cost_plain=10.0, settle_dsf=3.0, settle_plain=4.0,
                overshoot_dsf=1.0, overshoot_plain=2.0, tilt_dsf=10.0, tilt_plain=12.0)
    assert verdicts.dsf_claim(**args) == \
        'Holds for settling time and ITAE, at no price in overshoot or tilt'
    assert verdicts.dsf_claim(**{**args, 'overshoot_dsf': 3.0, 'tilt_dsf': 13.0}) == \
        'Holds for settling time and ITAE, at a price in overshoot and tilt'
    assert verdicts.dsf_claim(**{**args, 'settle_dsf': 5.0}).startswith('Does not hold')
    assert verdicts.dsf_claim(**{**args, 'cost_dsf': 11.0}).startswith('Does not hold')


def test_model_errors_claim_the_whole_grid_a_band_or_none():
    assert verdicts.model_error_claim((-60, 60), (-75, 300), MASS, INERTIA) == \
        'Holds over the whole grid of inertia errors and the whole grid of mass errors'
    assert verdicts.model_error_claim((-30, 60), (-75, 300), MASS, INERTIA) == \
        'Holds over the whole grid of inertia errors and a band of mass errors'
    assert verdicts.model_error_claim((math.nan, math.nan), (-75, 300), MASS, INERTIA) == \
        'Does not hold: the nominal plant does not track'


def test_a_claim_judged_cell_by_cell():
    assert verdicts.share_claim(12, 12) == 'Holds'
    assert verdicts.share_claim(5, 12) == 'Holds only in part'
    assert verdicts.share_claim(0, 12) == 'Does not hold'


def test_the_active_law_wins_the_transient_only_on_all_three():
    assert verdicts.active_wins_transient((0.1, 0.2), (1.0, 2.0), (3.0, 4.0))
    for dip, recovery, peak in (((0.3, 0.2), (1.0, 2.0), (3.0, 4.0)),
                                ((0.1, 0.2), (2.5, 2.0), (3.0, 4.0)),
                                ((0.1, 0.2), (1.0, 2.0), (5.0, 4.0))):
        assert not verdicts.active_wins_transient(dip, recovery, peak)
    assert verdicts.transient_words(True) == 'the active law wins the fault transient'
    assert verdicts.transient_words(False) == 'no clear win on the fault transient'


def test_the_envelope_change_and_what_knowing_buys():
    passive = {1: 0.6, 2: 0.6, 3: 0.6, 4: 0.6}
    assert verdicts.envelope_change(dict(passive), passive) == 'leaves it where it was'
    assert verdicts.envelope_change({**passive, 2: 0.55}, passive) == 'widens it on rotor(s) 2'
    assert verdicts.envelope_change({**passive, 3: 0.65}, passive) == \
        'narrows it on rotor(s) 3'
    assert verdicts.envelope_change({**passive, 2: 0.55, 3: 0.65}, passive) == \
        'changes it both ways'
    assert verdicts.what_knowing_buys(True, False) == 'transients, not survivable faults'
    assert verdicts.what_knowing_buys(True, True) == 'transients and survivable faults'
    assert verdicts.what_knowing_buys(False, True) == 'survivable faults'
    assert verdicts.what_knowing_buys(False, False) == \
        'neither transients nor survivable faults'


def test_still_tracks_against_the_run_without_the_condition():
    assert verdicts.still_tracks(True, True) == 'it still tracks'
    assert verdicts.still_tracks(False, True) == 'it no longer tracks'
    assert verdicts.still_tracks(False, False) == 'it does not track either'
    assert verdicts.still_tracks(True, False) == 'it tracks'


def test_the_nees_reading_against_its_band():
    band = (0.12, 2.79)
    assert verdicts.nees_reading(0.05, band).startswith('below its 95 % band (0.12-2.79): '
                                                        'the filter is conservative')
    assert verdicts.nees_reading(1.0, band).endswith('the filter is consistent')
    assert 'overconfident' in verdicts.nees_reading(3.5, band)


def test_the_laws_that_hold_the_weakest_rotor():
    assert verdicts.weakest_rotor_holders({'ftsmc': 0.6, 'aftsmc': 0.6, 'lqr': 0.7}) == \
        ['ftsmc', 'aftsmc']
    assert verdicts.weakest_rotor_holders({'ftsmc': 0.6, 'aftsmc': 0.55, 'lqr': 0.7}) == \
        ['aftsmc']
