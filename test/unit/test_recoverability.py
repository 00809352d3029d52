"""Recoverability: a run's label from physics alone, against hand-derived cases on the paper's
plus frame and on an X frame, against a general linear program on random frames and bounds,
and where each output keeps it (sim --out, campaign rows, a bag's metadata)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import linprog
import yaml

from quad_ftc_ros.core import model
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.core.recoverability import hover_label, recoverability, thrust_range
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.vehicle import load_model_config, parse_vehicle
from quad_ftc_ros.evaluation.metrics import bag_recoverability
from test.conftest import H_FRAME

REPO = Path(__file__).resolve().parents[2]

OS4 = load_model_config('os4').vehicle
X = load_model_config('example_x').vehicle
H = parse_vehicle(H_FRAME, 'H_FRAME').vehicle
# OS4: m g / 4 = 1.594 N of F_max 2.54 N. Level with the heading held, every rotor carries
# m g / 4: a lost rotor must keep k >= 0.6276. Level without yaw (plus frame: F1 = F3,
# F2 = F4): a lost rotor 1 leaves 2 k F_max + 2 F_max >= m g, k >= 0.2552.
YAW_BOUND = OS4.mass * OS4.gravity / (4 * OS4.max_thrust)
LEVEL_BOUND = OS4.mass * OS4.gravity / (2 * OS4.max_thrust) - 1.0


def label(vehicle, *faults, duration=5.0):
    return recoverability(vehicle, faults, duration).label


def loe(rotor, k, start=1.0, **keys):
    return Fault(rotor, k, start, **keys)


def stuck(rotor, thrust, start=1.0):
    return Fault(rotor, start=start, kind='stuck', thrust=thrust)


def test_the_issues_cases_on_the_paper_vehicle():
    assert label(OS4, loe(1, 0.7)) == 'yes'
    assert label(OS4, loe(1, 0.5)) == 'without_yaw'
    # F2 = F4 = 2.1 N leaves F1 = F3 = (6.377 - 4.2) / 2 = 1.09 N: level, but the yaw balance
    # F1 + F3 = F2 + F4 would need 2.1 N on each, 8.4 N in all
    assert label(OS4, stuck(4, 2.1)) == 'without_yaw'
    # F1 = F3 <= 0.76 N and F2 = F4 <= 0.76 N carry 3.05 N of 6.38
    assert label(OS4, loe(1, 0.3), loe(2, 0.3)) == 'no'


@pytest.mark.parametrize('rotor', [1, 2, 3, 4])
def test_each_bound_of_the_plus_frame_on_both_sides(rotor):
    assert label(OS4, loe(rotor, YAW_BOUND + 1e-4)) == 'yes'
    assert label(OS4, loe(rotor, YAW_BOUND - 1e-4)) == 'without_yaw'
    assert label(OS4, loe(rotor, LEVEL_BOUND + 1e-4)) == 'without_yaw'
    assert label(OS4, loe(rotor, LEVEL_BOUND - 1e-4)) == 'no'
    # a bound met exactly is met (the solve's rounding is not a refusal)
    assert label(OS4, loe(rotor, YAW_BOUND)) == 'yes'
    assert label(OS4, loe(rotor, LEVEL_BOUND)) == 'without_yaw'


def test_a_stuck_rotor_on_the_plus_frame():
    hover = OS4.hover_thrust
    assert label(OS4, stuck(2, hover)) == 'yes'
    assert label(OS4, stuck(2, hover + 0.01)) == 'without_yaw'
    assert label(OS4, stuck(2, OS4.max_thrust)) == 'without_yaw'    # F1 = F3 = 0.65 N
    # stuck at 0 N: F1 = F3 = 3.19 N > F_max
    assert label(OS4, stuck(2, 0.0)) == 'no'
    # the opposite rotor must match it: F4 = F2 within [0, F_max] and the other pair
    # F = (m g - 2 F2) / 2 <= F_max -> F2 >= m g / 2 - F_max = 0.648 N
    low = OS4.mass * OS4.gravity / 2 - OS4.max_thrust
    assert label(OS4, stuck(2, low + 1e-3)) == 'without_yaw'
    assert label(OS4, stuck(2, low - 1e-3)) == 'no'


def test_an_x_frame():
    # example_x: m g = 10.79 N, F_max 5 N. Level on an X: F1 = F2 and F3 = F4 (each diagonal
    # pair alike); with the heading held every rotor m g / 4 = 2.70 N, k >= 0.5396; without yaw
    # 2 k F_max + 2 F_max >= m g, k >= 0.079
    weight = X.mass * X.gravity
    assert label(X, loe(1, weight / (4 * X.max_thrust) + 1e-4)) == 'yes'
    assert label(X, loe(1, weight / (4 * X.max_thrust) - 1e-4)) == 'without_yaw'
    assert label(X, loe(1, 0.3)) == 'without_yaw'
    assert label(X, loe(1, 0.05)) == 'no'
    # two rotors of one diagonal pair (1 and 2): the other pair carries 10 N >= 10.79 - 3
    assert label(X, loe(1, 0.3), loe(2, 0.3)) == 'without_yaw'
    # one of each pair (1 and 3): both pairs at 1.5 N, 6 N of 10.79
    assert label(X, loe(1, 0.3), loe(3, 0.3)) == 'no'


def test_the_worst_stretch_of_time_counts():
    # apart, each of two losses is survivable without yaw; together they are not
    apart = label(OS4, loe(1, 0.3, 1.0, end=2.0), loe(2, 0.3, 3.0, end=4.0))
    together = label(OS4, loe(1, 0.3, 1.0, end=3.5), loe(2, 0.3, 3.0, end=4.0))
    assert (apart, together) == ('without_yaw', 'no')
    # a ramp counts at its lowest within the run: 1 -> 0.5 over 2 s from 1 s reaches 0.75 by
    # 2 s, and 0.5 in a 5 s run
    assert label(OS4, loe(1, 0.5, 1.0, kind='ramp', ramp=2.0), duration=2.0) == 'yes'
    assert label(OS4, loe(1, 0.5, 1.0, kind='ramp', ramp=2.0), duration=5.0) == 'without_yaw'
    assert label(OS4, loe(1, 0.5, 1.0, kind='intermittent', period=0.8, duty=0.5)) \
        == 'without_yaw'
    found = recoverability(OS4, [loe(1, 0.9, 0.5), loe(1, 0.5, 2.0)], 5.0)
    assert (found.label, found.since) == ('without_yaw', 2.0)
    assert 'rotor 1 loe k 0.5' in found.line()


def test_a_healthy_vehicle_too_heavy_to_hover_is_not_recoverable():
    heavy = dataclasses.replace(OS4, mass=4 * OS4.max_thrust / OS4.gravity * 1.01)
    assert label(heavy) == 'no'
    assert label(OS4) == 'yes'


def test_a_pwm_vehicle_cannot_go_below_the_thrust_of_its_lowest_command():
    pwm = load_model_config('rflymad_x450').vehicle
    low, high = thrust_range(pwm)
    assert low == pytest.approx(pwm.thrust_coeff * pwm.curve_wb ** 2) and high == pwm.max_thrust
    # a rotor stuck above hover asks its diagonal partner to carry as much and the other pair
    # less: refused once the other pair would need less than the lowest thrust
    weight = pwm.mass * pwm.gravity
    at_floor = weight / 2 - low        # the stuck pair's thrust that leaves the others at low
    assert label(pwm, stuck(1, at_floor - 1e-3)) == 'without_yaw'
    assert label(pwm, stuck(1, at_floor + 1e-3)) == 'no'


def lp_label(vehicle, bounds):
    """The same question as a general linear program (HiGHS): an independent answer."""
    weight = vehicle.mass * vehicle.gravity
    rows = [np.ones(4), vehicle.rotor_y, vehicle.rotor_x]
    for name, balances in (('yes', rows + [vehicle.rotor_spin]), ('without_yaw', rows)):
        rhs = [weight] + [0.0] * (len(balances) - 1)
        if linprog(np.zeros(4), A_eq=np.array(balances), b_eq=rhs, bounds=bounds,
                   method='highs').status == 0:
            return name
    return 'no'


def test_the_closed_form_answers_as_a_linear_program_on_random_frames_and_faults():
    rng = np.random.default_rng(5)
    seen = set()
    for vehicle in (OS4, X, H):
        for _ in range(300):
            high = vehicle.max_thrust
            bounds = []
            for _ in range(4):
                kind = rng.integers(3)
                k = rng.uniform(0.0, 1.0)
                bounds.append([(0.0, high), (0.0, k * high), (k * high, k * high)][kind])
            mass = vehicle.mass * rng.uniform(0.6, 1.3)
            varied = dataclasses.replace(vehicle, mass=mass)
            expected = lp_label(varied, bounds)
            # the linear program's own tolerance (1e-7) may differ within it of a bound
            assert hover_label(varied, bounds) == expected, (vehicle.name, bounds, mass)
            seen.add(expected)
    assert seen == {'yes', 'without_yaw', 'no'}


SCENARIO = {'name': 'stuck_hover', 'duration': 0.3, 'control_rate': 100.0,
            'faults': [{'rotor': 4, 'kind': 'stuck', 'thrust': 2.1, 'start': 0.1}]}


def test_sim_out_keeps_the_code(tmp_path):
    result = simulate(parse_scenario(SCENARIO, 'test'))
    assert int(result.arrays()['recoverable']) == 1
    healthy = simulate(parse_scenario({**SCENARIO, 'faults': []}, 'test'))
    assert int(healthy.arrays()['recoverable']) == 2
    heavy = parse_scenario({**SCENARIO, 'faults': [], 'plant': {'mass': 1.2}}, 'test')
    assert int(simulate(heavy).arrays()['recoverable']) == 0      # the plant's mass counts


def test_a_bag_gives_the_label_from_its_own_metadata():
    scenario = parse_scenario({**SCENARIO, 'plant': {'mass': 0.75}}, 'test')
    nominal = dataclasses.asdict(load_model_config('os4').vehicle)
    bag = SimpleNamespace(path='bag', custom_data={
        'quad_ftc_ros.vehicle': json.dumps(nominal),
        'quad_ftc_ros.scenario': json.dumps(scenario.record())})
    assert bag_recoverability(bag) == scenario.recoverability(OS4)
    # heavier by the plant's overrides: a stuck 2.1 N rotor leaves (7.36 - 4.2) / 2 = 1.58 N
    # for each other rotor, still level; with 1.3 kg nothing holds
    bag.custom_data['quad_ftc_ros.scenario'] = json.dumps(
        parse_scenario({**SCENARIO, 'plant': {'mass': 1.3}}, 'test').record())
    assert bag_recoverability(bag).label == 'no'
    assert bag_recoverability(SimpleNamespace(path='bag', custom_data={})) is None


@pytest.mark.slow
def test_sim_prints_the_label_and_out_keeps_it(tmp_path):
    path, out = tmp_path / 'stuck.yaml', tmp_path / 'run.npz'
    path.write_text(yaml.safe_dump(SCENARIO))
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'sim', str(path),
                           '--out', str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert ('recoverable: without yaw (from 0.100 s: rotor 4 stuck at 2.1 N; a level hover is '
            'attainable only with the heading turning)') in done.stdout
    assert int(np.load(out)['recoverable']) == 1


def test_a_recorded_bag_gives_its_label():
    from quad_ftc_ros.bags.reader import read_bag

    bag = read_bag(REPO / 'bags' / 'golden' / 'fig4_real_world', topics=['/quad/odom'])
    # its plant (0.7 kg) hovers on 1.717 N a rotor; rotor 2 stuck at 1.7 N from 12 s (while
    # rotor 3's ramp holds 0.8) leaves a level hover whose heading turns
    found = bag_recoverability(bag)
    assert (found.label, found.since) == ('without_yaw', 12.0)
    assert found == load_scenario('fig4_real_world').recoverability(OS4)


def test_the_hold_time_is_until_the_vehicle_first_leaves_its_ball():
    from quad_ftc_ros.evaluation.metrics import HOLD_ALTITUDE, HOLD_RADIUS, hold_time

    scenario = parse_scenario({**SCENARIO, 'duration': 3.0,
                               'reference': {'x': 1.0, 'y': 0.0, 'z': 2.0}}, 'test')
    t = np.arange(300) * 0.01
    state = np.zeros((300, 12))
    state[:, model.X], state[:, model.Z] = 1.0, 2.0

    def held(state):
        return hold_time(SimpleNamespace(scenario=scenario, t=t, state=state))
    assert held(state) == math.inf
    for column, edge in ((model.X, HOLD_RADIUS), (model.Y, HOLD_RADIUS),
                         (model.Z, HOLD_ALTITUDE)):
        away = state.copy()
        away[150:, column] += edge             # on the edge: still inside
        assert held(away) == math.inf, column
        away[200:, column] += 1e-6             # past it from 2.0 s: 1.9 s after the onset
        assert held(away) == pytest.approx(1.9), column
    # horizontally the distance counts, not each axis: 0.8 m on x and on y is 1.13 m
    diagonal = state.copy()
    diagonal[100:, model.X] += 0.8
    diagonal[100:, model.Y] += 0.8
    assert held(diagonal) == pytest.approx(0.9)
    lost = state.copy()
    lost[250:] = np.nan
    assert held(lost) == pytest.approx(2.4)
    # leaving before the fault does not count; without a fault there is nothing to hold
    early = state.copy()
    early[:5, model.Z] += 1.0
    assert held(early) == math.inf
    healthy = parse_scenario({**SCENARIO, 'faults': []}, 'test')
    assert math.isnan(hold_time(SimpleNamespace(scenario=healthy, t=t, state=state)))
