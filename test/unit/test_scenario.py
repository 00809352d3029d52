"""Scenario and parameter files: the bundled ones load, bad ones are refused in one line."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.scenario import bundled_scenarios, load_scenario
from quad_ftc_ros.core.vehicle import load_model_config

GOOD = textwrap.dedent('''\
    name: t
    duration: 1.0
    control_rate: 200.0
    reference: {x: 1.0}
    faults:
      - {rotor: 2, k: 0.5, start: 0.5, end: null}
    delays: table1
    ''')


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / 'scenario.yaml'
    path.write_text(text)
    return path


def test_bundled_scenarios_load():
    assert {'nominal', 'paper_fig4_ftsmc', 'paper_fig4_dsf', 'delayed_inferior'} <= set(
        bundled_scenarios())
    for name in bundled_scenarios():
        scenario = load_scenario(name)
        assert scenario.steps == round(scenario.duration * scenario.control_rate)


def test_good_file_loads(tmp_path):
    scenario = load_scenario(str(write(tmp_path, GOOD)))
    assert scenario.faults[0].rotor == 2 and scenario.delays[0] == 0.25
    assert scenario.reference.x == 1.0 and scenario.steps == 200


BAD = [
    ('unknown top-level key', GOOD + 'wind: 3\n', 'wind', 'unknown key'),
    ('rotor out of range', GOOD.replace('rotor: 2', 'rotor: 5'), 'faults[0].rotor', '1..4'),
    ('k above 1', GOOD.replace('k: 0.5', 'k: 1.5'), 'faults[0].k', r'within \[0, 1\]'),
    ('k negative', GOOD.replace('k: 0.5', 'k: -0.1'), 'faults[0].k', r'within \[0, 1\]'),
    ('negative duration', GOOD.replace('duration: 1.0', 'duration: -1.0'), 'duration', '> 0'),
    ('zero rate', GOOD.replace('control_rate: 200.0', 'control_rate: 0'), 'control_rate',
     r'within \[1, 100000\] Hz'),
    ('negative delay', GOOD.replace('delays: table1', 'delays: {x: -0.1}'), 'delays.x', '>= 0'),
    ('delay not whole periods', GOOD.replace('delays: table1', 'delays: {x: 0.0033}'),
     'delays.x', 'whole number of control periods'),
    ('unknown state in delays', GOOD.replace('delays: table1', 'delays: {q: 0.01}'),
     'delays.q', 'unknown state'),
    ('missing name', GOOD.replace('name: t\n', ''), 'name', 'missing required key'),
    ('non-numeric duration', GOOD.replace('duration: 1.0', 'duration: long'), 'duration',
     'expected a number'),
    ('non-finite reference', GOOD.replace('{x: 1.0}', '{x: .nan}'), 'reference.x', 'finite'),
    ('overlapping faults', GOOD.replace('delays:', '  - {rotor: 2, k: 0.9, start: 0.7}\ndelays:'),
     'faults[1]', 'overlaps'),
    ('end before start', GOOD.replace('end: null', 'end: 0.2'), 'faults[0].end', 'after start'),
    ('unknown delay preset', GOOD.replace('delays: table1', 'delays: tableII'), 'delays',
     'expected'),
    ('unknown controller', GOOD + 'controller: pid\n', 'controller',
     "'pid': unknown controller .known: ftsmc, lqr, aftsmc"),
    ('unknown law parameter', GOOD + 'controller: {name: lqr, params: {q: {w: 1.0}}}\n',
     'controller.params.q.w', r'unknown key .*\(law lqr\)'),
    ('ill-typed law parameter', GOOD + 'controller: {name: ftsmc, params: {switching: 3}}\n',
     'controller.params.switching', r'expected a string, got 3 \(law ftsmc\)'),
    ('bad law parameter', GOOD + 'controller: {name: aftsmc, params: {detection_delay: 0}}\n',
     'controller.params.detection_delay', r'must be > 0 s'),
    ('unknown controller key', GOOD + 'controller: {name: lqr, gains: {}}\n',
     'controller.gains', 'unknown key'),
    ('unknown vehicle', GOOD + 'vehicle: os5\n', 'vehicle', 'no such vehicle file or bundled'),
    ('vehicle file missing', GOOD + 'vehicle: /nonexistent/x.yaml\n', 'vehicle',
     'cannot read file'),
    ('vehicle not a name', GOOD + 'vehicle: [os4]\n', 'vehicle', 'expected a vehicle name'),
    ('a stuck thrust above the vehicle limit', GOOD.replace('delays: table1', 'delays: table1\n'
     'vehicle: example_x').replace("{rotor: 2, k: 0.5", "{rotor: 2, kind: stuck, thrust: 5.5"),
     'faults[0].thrust', r'within \[0, 5'),
]


@pytest.mark.parametrize('text, key, reason', [case[1:] for case in BAD],
                         ids=[case[0] for case in BAD])
def test_bad_scenarios_are_refused_naming_file_and_key(tmp_path, text, key, reason):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=reason) as info:
        load_scenario(str(path))
    assert info.value.source == str(path)
    assert info.value.key == key


@pytest.mark.parametrize('text, message', [('', 'file is empty'), ('a: [1,\n', 'not valid YAML'),
                                           ('- 1\n- 2\n', 'expected a mapping')])
def test_empty_or_malformed_yaml(tmp_path, text, message):
    with pytest.raises(ConfigError, match=message):
        load_scenario(str(write(tmp_path, text)))


@pytest.mark.slow
def test_cli_reports_one_line_and_exit_status_2(tmp_path):
    path = write(tmp_path, GOOD.replace('rotor: 2', 'rotor: 7'))
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'sim', str(path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and 'faults[0].rotor' in lines[0]
    assert 'Traceback' not in done.stderr


def test_vehicle_parameters_come_from_yaml(tmp_path):
    config = load_model_config()
    assert config.vehicle.drag_coeff == 7.5e-7 and config.vehicle.mass == 0.65
    bundled = Path(__file__).resolve().parents[2] / 'msg_configs' / 'vehicles'
    (tmp_path / 'os4.yaml').write_text(
        (bundled / 'os4.yaml').read_text().replace('mass: 0.65', 'mass: -1'))
    with pytest.raises(ConfigError, match=r'os4.yaml: mass: must be > 0'):
        load_model_config(str(tmp_path / 'os4.yaml'))


@pytest.mark.slow
def test_sim_out_saves_every_array(tmp_path):
    out = tmp_path / 'run.npz'
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'sim', 'nominal',
                           '--out', str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    arrays = np.load(out)
    for name in ('t', 'state', 'state_delayed', 'effort', 'thrust_cmd', 'thrust_applied',
                 'fault_k'):
        assert arrays[name].shape[0] == 4000, name
    assert arrays['state'].shape == (4000, 12)
    assert 'settling' in done.stdout


def test_an_estimator_option_replaces_the_scenarios_and_a_bad_one_names_the_option(capsys):
    from quad_ftc_ros.cli import main

    scenario = load_scenario('hover_fault', estimator='mm')
    assert scenario.estimator.name == 'mm' and load_scenario('hover_fault').estimator is None
    assert load_scenario('hover_fault_mm', estimator='oracle').estimator is None
    assert main(['sim', 'hover_fault', '--controller', 'aftsmc', '--estimator', 'mm']) == 0
    assert 'fault estimation (mm)' in capsys.readouterr().out
    for option, name, says in (('--estimator', 'bogus', "unknown estimator"),
                               ('--state-estimator', 'ekf', 'sensors.imu: missing')):
        assert main(['sim', 'hover_fault', option, name]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and f'with {option} {name}: ' in err and says in err
