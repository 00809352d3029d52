"""Vehicle description files: the schema's refusals, the geometry every module takes from the
file, the thrust curve, the rotor lag, and a frame the project does not ship flown by every
built-in law with its physics checked against the file."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from quad_ftc_ros.core.closed_loop import simulate, simulate_batch
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.estimators.ekf import EffectivenessEkf, EkfParams
from quad_ftc_ros.core.mixer import mix, mixing_matrix
from quad_ftc_ros.core.model import allocation, held_input_accelerations, residual_rotor_speed
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario
from quad_ftc_ros.core.vehicle import (
    command_from_thrust,
    geometry_problem,
    load_model_config,
    parse_vehicle,
    thrust_from_command,
    VehicleParams,
)
from quad_ftc_ros.evaluation.executor import evaluate_in_process
from test.conftest import H_FRAME

REPO = Path(__file__).resolve().parents[2]
BUNDLED = ('os4', 'rflymad_x450', 'example_x')
LAWS = ('ftsmc', 'lqr', 'aftsmc')
OTHER_X = H_FRAME


def vehicle_file(tmp_path: Path, data: dict, name: str = 'vehicle.yaml') -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def other_scenario(tmp_path: Path, law: str, reference: dict) -> dict:
    return {'name': f'other_{law}', 'duration': 8.0, 'vehicle': str(vehicle_file(tmp_path,
                                                                                 OTHER_X)),
            'controller': law, 'reference': reference}


def test_os4_is_the_default_vehicle_field_for_field():
    """The nodes' defaults (VehicleParams()) are the bundled os4, which every golden flies."""
    assert load_model_config().vehicle == VehicleParams()
    assert load_model_config('os4') == load_model_config()


def test_the_plus_frame_efforts_are_the_papers_differences_bit_for_bit():
    vehicle = VehicleParams()
    rng = np.random.default_rng(4)
    for f1, f2, f3, f4 in rng.uniform(0.0, 2.54, (200, 4)):
        u = allocation(np.array([f1, f2, f3, f4]), vehicle)
        assert u[0] == f1 + f2 + f3 + f4 and u[1] == f4 - f2 and u[2] == f3 - f1
        assert u[3] == vehicle.drag_coeff / vehicle.thrust_coeff * (f2 + f4 - f1 - f3)
        b = vehicle.thrust_coeff
        assert residual_rotor_speed([f1, f2, f3, f4], vehicle) == (
            math.sqrt(f2 / b) + math.sqrt(f4 / b) - math.sqrt(f1 / b) - math.sqrt(f3 / b))


@pytest.mark.parametrize('name', BUNDLED)
def test_the_mixer_inverts_the_allocation_of_every_bundled_vehicle(name):
    vehicle = load_model_config(name).vehicle
    matrix = mixing_matrix(vehicle)
    columns = np.column_stack([allocation(column, vehicle) for column in matrix.T])
    np.testing.assert_allclose(columns, np.eye(4), atol=1e-12)
    hover = mix(np.array([vehicle.mass * vehicle.gravity, 0.0, 0.0, 0.0]), vehicle).thrusts
    np.testing.assert_allclose(hover, vehicle.hover_thrust, rtol=1e-12)


def test_the_x450_is_rflymads_quad_x_with_a_curve_that_holds_its_weight_at_the_logs_hover():
    vehicle = load_model_config('rflymad_x450').vehicle
    front_right, rear_left, front_left, rear_right = zip(vehicle.rotor_x, vehicle.rotor_y)
    assert front_right[0] > 0 > front_right[1] and rear_left[0] < 0 < rear_left[1]
    assert front_left[0] > 0 and front_left[1] > 0 and rear_right[0] < 0 and rear_right[1] < 0
    assert vehicle.rotor_spin == (-1.0, -1.0, 1.0, 1.0)        # 1 and 2 counter-clockwise
    assert vehicle.arm_length == pytest.approx(0.225, abs=1e-6)   # 450 mm diagonal
    # 1266.5 us: the hover command measured in RflyMAD's logs (the file's comment).
    weight = vehicle.mass * vehicle.gravity
    assert 4 * thrust_from_command(vehicle, 1266.5) == pytest.approx(weight, rel=0.10)
    assert vehicle.max_thrust == pytest.approx(thrust_from_command(vehicle, 2000.0), rel=1e-12)


def test_the_thrust_curve_and_its_inverse():
    vehicle = load_model_config('rflymad_x450').vehicle
    pwm = np.linspace(1000.0, 2000.0, 41)
    thrust = thrust_from_command(vehicle, pwm)
    assert np.all(np.diff(thrust) > 0.0)
    sigma = (pwm - 1000.0) / 1000.0
    np.testing.assert_allclose(thrust, 1.49e-5 * (646.53 * sigma + 324.68) ** 2, rtol=1e-12)
    for value, force in zip(pwm, thrust):
        assert command_from_thrust(vehicle, float(force)) == pytest.approx(value, abs=1e-9)
    assert thrust_from_command(vehicle, 900.0) == thrust_from_command(vehicle, 1000.0)
    assert thrust_from_command(vehicle, 2500.0) == thrust_from_command(vehicle, 2000.0)
    os4 = VehicleParams()
    assert thrust_from_command(os4, 1.25) == 1.25 and command_from_thrust(os4, 1.25) == 1.25


BAD = {
    'three rotors': (lambda d: d['rotors'].pop(), 'rotors: a quadrotor has 4 rotors, got 3'),
    'five rotors': (lambda d: d['rotors'].append(dict(d['rotors'][0])),
                    'rotors: a quadrotor has 4 rotors, got 5'),
    'rotors on one line': (lambda d: [r.update(position=[x, 0.0, 0.0]) for r, x in
                                      zip(d['rotors'], (0.1, -0.1, 0.2, -0.2))],
                           'singular allocation'),
    'centroid off the centre of mass': (lambda d: d['rotors'][0].update(position=[0.2, -0.2,
                                                                                  0.0]),
                                        "centroid"),
    'three clockwise rotors': (lambda d: d['rotors'][0].update(spin='cw'),
                               'two rotors must turn clockwise'),
    'spins on one side': (lambda d: [d['rotors'][i].update(spin=s) for i, s in
                                     ((0, 'ccw'), (1, 'cw'), (2, 'ccw'), (3, 'cw'))],
                          'yaw cannot be separated'),
    'a spin that is no spin': (lambda d: d['rotors'][2].update(spin='left'),
                               "rotors[2].spin: expected 'cw' or 'ccw'"),
    'missing mass': (lambda d: d.pop('mass'), 'mass: missing'),
    'negative mass': (lambda d: d.update(mass=-1.0), 'mass: must be > 0'),
    'unknown key': (lambda d: d.update(wingspan=1.0), 'wingspan: unknown key'),
    'two inertias': (lambda d: d.update(inertia=[0.01, 0.01]), 'inertia: expected a list of 3'),
    'torque given twice': (lambda d: d['thrust'].update(thrust_coeff=1e-5, drag_coeff=1e-7),
                           'torque_ratio: give the yaw moment of a rotor once'),
    'no torque at all': (lambda d: d.pop('torque_ratio'), 'torque_ratio: give the yaw moment'),
    'no thrust limit': (lambda d: d['thrust'].pop('max'), 'thrust.max: missing'),
    'rotor speeds without b': (lambda d: d.update(rotor_inertia=1e-5),
                               'thrust.thrust_coeff: missing'),
    'pwm with a limit': (lambda d: d.update(thrust={'command': 'pwm', 'max': 5.0}),
                         "thrust.max: unknown key"),
    'pwm missing Ct': (lambda d: (d.pop('torque_ratio'), d.update(thrust={
        'command': 'pwm', 'pwm_min': 1000, 'pwm_max': 2000, 'Cr': 600, 'wb': 100, 'Cm': 1e-7})),
                       'thrust.Ct: missing'),
    'pwm range upside down': (lambda d: (d.pop('torque_ratio'), d.update(thrust={
        'command': 'pwm', 'pwm_min': 2000, 'pwm_max': 1000, 'Cr': 600, 'wb': 100, 'Ct': 1e-5,
        'Cm': 1e-7})), 'thrust.pwm_max: must be above pwm_min'),
    'an unknown command': (lambda d: d['thrust'].update(command='dshot'),
                           "thrust.command: expected 'newtons' or 'pwm'"),
    'body drag': (lambda d: d.update(drag=[0.1, 0.1, 0.0]), 'drag: linear body drag is not'),
}


@pytest.mark.parametrize('case', sorted(BAD))
def test_a_bad_vehicle_is_one_line_naming_the_file_and_key(tmp_path, case):
    data = yaml.safe_load(yaml.safe_dump(OTHER_X))
    change, reason = BAD[case]
    change(data)
    path = vehicle_file(tmp_path, data)
    with pytest.raises(ConfigError) as caught:
        load_model_config(str(path))
    message = str(caught.value)
    assert reason in message and str(path) in message and '\n' not in message


def test_a_scenario_names_its_vehicle_and_plant_overrides_apply_on_top(tmp_path):
    scenario = parse_scenario({'name': 's', 'duration': 1.0, 'vehicle': 'example_x',
                               'plant': {'mass': 1.2}}, 'test')
    assert scenario.vehicle == 'example_x' and scenario.model_config().vehicle.mass == 1.1
    assert scenario.plant_vehicle(scenario.model_config().vehicle).mass == 1.2
    record = {key: value for key, value in scenario.record().items() if key != 'source'}
    assert parse_scenario(record, 'record').vehicle == 'example_x'
    assert 'vehicle' not in load_scenario('nominal').record()     # goldens' records as before
    # A file by a relative path is kept absolute, so that a bag's record finds it anywhere.
    path = vehicle_file(tmp_path, OTHER_X)
    record = parse_scenario({'name': 's', 'duration': 1.0, 'vehicle': str(path)}, 't').record()
    assert record['vehicle'] == str(path.resolve())
    with pytest.raises(ConfigError, match=r"vehicle: 'nope': nope: no such vehicle file or "
                                          r'bundled name \(bundled: example_x, os4, '
                                          r'rflymad_x450\)'):
        parse_scenario({'name': 's', 'duration': 1.0, 'vehicle': 'nope'}, 'test')
    with pytest.raises(ConfigError, match=r'plant.arm_length: unknown vehicle parameter'):
        parse_scenario({'name': 's', 'duration': 1.0, 'plant': {'arm_length': 0.3}}, 'test')
    with pytest.raises(ConfigError, match=r'faults\[0\].thrust'):       # the vehicle's F_max
        parse_scenario({'name': 's', 'duration': 1.0, 'vehicle': 'example_x', 'faults': [
            {'rotor': 1, 'kind': 'stuck', 'thrust': 5.5, 'start': 0.5}]}, 'test')
    assert parse_scenario({'name': 's', 'duration': 1.0, 'faults': [      # os4's is 2.54 N
        {'rotor': 1, 'kind': 'stuck', 'thrust': 2.5, 'start': 0.5}]}, 'test').faults


def test_each_rotors_moment_about_the_centre_of_mass_is_what_its_position_says():
    """One rotor at a time pushed above hover: the body's angular acceleration is
    (y_i dF / Ix, -x_i dF / Iy, s_i c dF / Iz), and the climb dF / m."""
    vehicle = parse_vehicle(OTHER_X, 'test').vehicle
    hover = np.full(4, vehicle.hover_thrust)
    for i, rotor in enumerate(OTHER_X['rotors']):
        x, y, _ = rotor['position']
        spin = 1.0 if rotor['spin'] == 'cw' else -1.0
        thrusts = hover.copy()
        thrusts[i] += 0.3
        efforts = allocation(thrusts, vehicle)
        ax, ay, az, p, q, r = held_input_accelerations(vehicle, *efforts, 0.0)(
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        assert (ax, ay) == (0.0, 0.0)
        assert az == pytest.approx(0.3 / vehicle.mass, rel=1e-9)
        assert p == pytest.approx(y * 0.3 / vehicle.inertia_x, rel=1e-9)
        assert q == pytest.approx(-x * 0.3 / vehicle.inertia_y, rel=1e-9)
        assert r == pytest.approx(spin * 0.02 * 0.3 / vehicle.inertia_z, rel=1e-9)


@pytest.mark.parametrize('law', LAWS)
def test_a_frame_the_project_does_not_ship_hovers_and_steps_under_every_law(tmp_path, law):
    """Hover: the thrusts sum to m g within 0.5 % and are equal within 1 %; the step to
    (1, -1, 0.5) m is reached."""
    hover = simulate(parse_scenario(other_scenario(tmp_path, law, {}), 'hover'))
    settled = hover.thrust_applied[-200:]
    weight = OTHER_X['mass'] * 9.81
    assert np.all(np.abs(settled.sum(axis=1) / weight - 1.0) < 0.005)
    assert np.all(settled.max(axis=1) / settled.min(axis=1) - 1.0 < 0.01)
    assert np.abs(hover.state[-1]).max() < 1e-6
    step = simulate(parse_scenario(other_scenario(
        tmp_path, law, {'x': 1.0, 'y': -1.0, 'z': 0.5}), 'step'))
    final = step.state[-1]
    assert abs(final[0] - 1.0) < 0.02 and abs(final[2] + 1.0) < 0.02
    assert abs(final[4] - 0.5) < 0.02
    assert np.all(step.thrust_applied <= OTHER_X['thrust']['max'] + 1e-12)
    assert step.config.vehicle.name == 'test_h'


def test_a_rotor_that_lags_its_command_follows_the_first_order_response():
    vehicle = dataclasses.replace(load_model_config('example_x').vehicle,
                                  motor_time_constant=0.02)
    config = load_model_config('example_x')
    plant = Plant(vehicle, config.rotor, substeps=5, initial_state=np.zeros(12))
    command = np.array([3.0, 2.0, 3.0, 2.0])
    start = vehicle.hover_thrust
    for step in range(1, 4):
        plant.step(command, 0.005)
        expected = command + (start - command) * math.exp(-0.005 * step / 0.02)
        np.testing.assert_allclose(plant.produced_thrusts(command), expected, rtol=1e-12)
    instant = Plant(load_model_config('example_x').vehicle, config.rotor, substeps=5,
                    initial_state=np.zeros(12))
    instant.step(command, 0.005)
    lagged = Plant(vehicle, config.rotor, substeps=5, initial_state=np.zeros(12))
    lagged.step(command, 0.005)
    # After one period the lagged vehicle has turned less than the instant one.
    assert 0.0 < lagged.state[9] < instant.state[9] or 0.0 > lagged.state[9] > instant.state[9]


def test_the_effectiveness_ekf_models_the_rotor_lag_of_its_vehicle():
    """On the X450 (13.6 ms lag) the EKF isolates the fault and raises no false alarm; with
    its lag model removed (the vehicle told it has none) it declares a healthy rotor."""
    base = {key: value for key, value in load_scenario('hover_fault_ekf').record().items()
            if key != 'source'}
    scenario = parse_scenario({**base, 'vehicle': 'rflymad_x450', 'duration': 4.0}, 'x450')
    result = simulate(scenario)
    assert result.fault_decision[-1].tolist() == [1.0, 0.0, 0.0, 0.0]
    assert not result.fault_decision[:, 1:].any()
    x450 = load_model_config('rflymad_x450').vehicle
    unaware = EffectivenessEkf(dataclasses.replace(x450, motor_time_constant=0.0), EkfParams(),
                               control_rate=200.0, delays=np.zeros(12))
    aware = EffectivenessEkf(x450, EkfParams(), control_rate=200.0, delays=np.zeros(12))
    false_alarms, k_hat = {}, {}
    for name, ekf in (('unaware', unaware), ('aware', aware)):
        declared = np.zeros(4, dtype=bool)
        for k, state in enumerate(result.state_delayed):
            estimate = ekf.update(k * 5_000_000, state, result.thrust_cmd[max(k - 1, 0)])
            declared |= estimate.faulty
        false_alarms[name], k_hat[name] = declared[1:].any(), estimate.k_hat[0]
    assert not false_alarms['aware'] and k_hat['aware'] == pytest.approx(0.7, abs=0.01)
    assert false_alarms['unaware']


def test_a_batch_flies_one_vehicle_and_the_executor_groups_by_vehicle():
    os4 = load_scenario('hover_fault')
    x450 = load_scenario('x450_hover')
    short = [dataclasses.replace(s, duration=1.0) for s in (os4, x450, os4)]
    with pytest.raises(ValueError, match='a batch flies one vehicle'):
        simulate_batch(short)
    finals = evaluate_in_process(lambda r: r.state[-1], short, None, signals=('state',))
    for scenario, final in zip(short, finals):
        np.testing.assert_allclose(final, simulate(scenario).state[-1], rtol=0, atol=1e-9)


@pytest.mark.parametrize('law', LAWS)
@pytest.mark.parametrize('name, target', [('x450_hover', (0.0, 0.0)),
                                          ('x450_fig4', (10.0, 10.0))])
def test_the_x450_scenarios_fly_under_every_law(name, target, law):
    """The bundled X450 scenarios (a motor fault each) end at their reference, within the
    thrust limit of the vehicle's curve, whichever built-in law flies them. The LQR has no
    integral: under the fault it holds off the reference by what its gains leave."""
    result = simulate(load_scenario(name, controller=law))
    assert result.config.vehicle.name == 'rflymad_x450'
    final = result.state[-1]
    offset, height = (4.0, 0.1) if law == 'lqr' else (0.05, 0.05)      # [m]
    assert np.hypot(final[0] - target[0], final[2] - target[1]) < offset
    assert abs(final[4]) < height and np.isfinite(result.state).all()
    assert np.abs(final[[1, 3, 5]]).max() < 0.01         # settled: the vehicle is at rest
    assert result.thrust_cmd.max() <= result.config.vehicle.max_thrust + 1e-9


def test_the_geometry_rules_hold_to_their_tolerance_and_bind_node_parameters():
    """A centroid a micrometre off is off (the tolerance is 1e-9 of the arm); the arm length
    is the rotors', spins are +-1, the command a known kind: in a file and in the parameters
    a node is given alike (VehicleParams.validate)."""
    x = [0.12, -0.12, 0.12, -0.12]
    y = [-0.2, 0.2, 0.2, -0.2]
    spin = [-1.0, -1.0, 1.0, 1.0]
    assert geometry_problem(x, y, spin) is None
    assert 'centroid' in geometry_problem([x[0] + 4e-6, *x[1:]], y, spin)
    os4 = VehicleParams()
    assert os4.validate() is None
    assert dataclasses.replace(os4, arm_length=0.3).validate()[0] == 'arm_length'
    assert dataclasses.replace(os4, rotor_spin=(-1.0, 0.5, -1.0, 1.0)).validate()[0] == \
        'rotor_spin'
    assert dataclasses.replace(os4, command='dshot').validate()[0] == 'command'
    assert dataclasses.replace(os4, rotor_x=(0.23, 0.0, -0.23, 0.1)).validate()[0] == 'rotor_x'
