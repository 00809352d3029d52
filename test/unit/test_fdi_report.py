"""The FDI section's verdicts follow their numbers: the threshold trade-off read from rows with
known sweeps, and the stuck-rotor summary."""

from __future__ import annotations

import json
import math

from quad_ftc_ros.evaluation.fdi import THRESHOLDS
from quad_ftc_ros.reports.fdi import (
    stuck,
    trade_off,
    trade_off_figure,
    trade_off_numbers,
    TRADE_OFF_PNG,
)

LEVEL_1 = json.dumps({'noise': {'x': 0.01}})


def row(kind: str, alarm_level: float, first_declared: float, k: float = 0.7) -> dict:
    fault = {'rotor': 1, 'k': k, 'start': 2.0, **({} if kind == 'loe' else {'kind': kind})}
    return {'faults': json.dumps([fault]), 'sensors': LEVEL_1, 'faults.0.k': k,
            'alarm_level': alarm_level,
            # declared 10 ms later per 0.02 of threshold, never above 0.2
            'detection_at': [first_declared + 0.5 * (h - THRESHOLDS[0]) if h <= 0.2
                             else math.inf for h in THRESHOLDS]}


def test_the_trade_off_names_the_lowest_threshold_without_a_false_alarm(tmp_path):
    runs = [row('loe', 0.07, 0.02), row('loe', 0.09, 0.03),
            row('intermittent', 0.25, 0.02)]          # its off-periods do not count
    healthy = [{'alarm_level': 0.05}, {'alarm_level': 0.11}]
    sweep = trade_off_numbers(runs, healthy)
    trade_off_figure(sweep, 0.12, tmp_path)
    assert (tmp_path / TRADE_OFF_PNG).stat().st_size > 0
    text = trade_off(sweep, 0.12, {TRADE_OFF_PNG})
    assert f'![trade-off](figures/{TRADE_OFF_PNG})' in text
    assert 'without a false alarm in either campaign at noise level 1 or less is 0.12' in text
    assert 'the threshold in use, 0.12, is that one' in text
    line = next(r for r in text.splitlines() if r.startswith('| 0.1 |'))
    assert line.split('|')[5].strip() == '0%' and line.split('|')[6].strip() == '50%'
    assert 'without a false alarm in either campaign at noise level 1 or less is 0.14' in \
        trade_off(trade_off_numbers(runs, healthy + [{'alarm_level': 0.13}]), 0.12, set())


def test_the_stuck_summary_splits_at_hover_thrust():
    def stuck_row(thrust, detected, alarm):
        return {'sensors': '{}', 'faults.0.thrust': thrust, 'tracks': False,
                'detection_time': 0.03 if detected else math.inf, 'isolated': 0.0,
                'false_alarm': alarm}
    text = stuck([stuck_row(1.0, True, True), stuck_row(2.0, False, False),
                  stuck_row(1.2, True, False)], 1.59)
    assert 'declared to the end in 100% of the runs that stick it below hover thrust and in ' \
        '0% of those above, a healthy rotor is declared as well in 33% of all 3 runs' in text
