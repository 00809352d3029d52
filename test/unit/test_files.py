"""Files a user may hand over by mistake: each is one line naming the file and the problem, and a
YAML 1.2 number or a byte order mark is no mistake."""

from __future__ import annotations

from pathlib import Path
import subprocess
import sys

import pytest

from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.params import load_yaml
from quad_ftc_ros.core.scenario import load_scenario

GOOD = 'name: t\nduration: 1.0\nreference: {x: 1.0}\n'
BAD = {
    'binary': (b'\x7fELF\x02\x01\x01\x00\x00\x00', 'a binary file, not YAML text'),
    'latin-1': ('name: caf\xe9\nduration: 1.0\n'.encode('latin-1'),
                'not UTF-8 text (byte 0xe9 at offset 9)'),
    'tab': (b'name: t\nreference:\n\tx: 1.0\nduration: 1.0\n',
            'a tab at line 3 (YAML indents with spaces only)'),
    'duplicate key': (b'name: t\nduration: 1.0\nduration: 2.0\n',
                      'duration: given twice (lines 2 and 3); one of them would be lost'),
    'nested duplicate': (b'name: t\nduration: 1.0\nreference: {x: 1.0, x: 2.0}\n',
                         'x: given twice (lines 3 and 3)'),
    'empty': (b'', 'file is empty'),
    'not a mapping': (b'- 1\n- 2\n', 'expected a mapping at top level, got list'),
    'infinite duration': (b'name: t\nduration: .inf\n', 'duration: must be finite, got inf'),
    'duration too long to keep': (b'name: t\nduration: 1e12\n', 'duration: 1e+12 s is '
                                  '200000000000000 steps, whose arrays take'),
}


@pytest.mark.parametrize('case', sorted(BAD))
def test_a_bad_file_is_one_line_naming_it_and_the_problem(tmp_path, case):
    data, message = BAD[case]
    path = tmp_path / 'scenario.yaml'
    path.write_bytes(data)
    with pytest.raises(ConfigError) as info:
        scenario = load_scenario(str(path))
        from quad_ftc_ros.core.closed_loop import check_memory
        check_memory(scenario)
    line = str(info.value)
    assert line.startswith(f'{path}: ') and message in line and '\n' not in line, line


def test_a_folder_given_as_a_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match=f'^{tmp_path}: is a folder, not a file$'):
        load_yaml(tmp_path)


@pytest.mark.parametrize('text, value', [('1e12', 1e12), ('-2E-3', -2e-3), ('+5e+1', 50.0),
                                         ('1.5e3', 1500.0), ('.5e1', 5.0), ('.5', 0.5), ('7', 7),
                                         ('1_000', 1000), ('"1e3"', '1e3')])
def test_numbers_in_every_yaml_1_2_form_are_numbers(tmp_path, text, value):
    path = tmp_path / 'n.yaml'
    path.write_text(f'v: {text}\n')
    assert load_yaml(path)['v'] == value and type(load_yaml(path)['v']) is type(value)


def test_a_byte_order_mark_is_no_error(tmp_path):
    path = tmp_path / 'bom.yaml'
    path.write_bytes(b'\xef\xbb\xbf' + GOOD.encode())
    assert load_scenario(str(path)).name == 't'


def test_a_campaign_file_and_its_base_are_checked_the_same_way(tmp_path):
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(b'\x00\x01\x02')
    with pytest.raises(ConfigError, match='binary.yaml: a binary file, not YAML text$'):
        load_campaign(str(binary))
    campaign = tmp_path / 'c.yaml'
    campaign.write_text(f'name: c\nbase: {binary}\ngrid: {{seed: [1, 2]}}\n')
    with pytest.raises(ConfigError, match=r'c.yaml: base: a binary file, not YAML text$'):
        load_campaign(str(campaign))


@pytest.mark.slow
@pytest.mark.parametrize('command', ['sim', 'run', 'campaign'])
def test_every_command_gives_the_line_and_exit_2(tmp_path, command):
    path = tmp_path / 'bad.yaml'
    path.write_bytes(b'\x00binary')
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', command, str(path)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr == (f'quad-ftc {command}: error: {path}: a binary file, not YAML '
                           'text\n'), done.stderr
    assert not list(Path(tmp_path).glob('bags'))


def test_a_run_too_long_to_keep_is_an_error_row_and_its_chunk_goes_on():
    import dataclasses

    from quad_ftc_ros.campaigns.engine import chunk_rows
    from quad_ftc_ros.core.vehicle import load_model_config

    short = dataclasses.replace(load_scenario('nominal'), duration=0.5)
    huge = dataclasses.replace(short, duration=1e9)
    rows = chunk_rows(([('c0', short), ('c1', huge), ('c2', short)], load_model_config()))
    assert [row['status'] for row in rows] == ['ok', 'error', 'ok']
    assert rows[1]['error'].startswith('the simulation raised '), rows[1]['error']
    assert any(word in rows[1]['error'] for word in ('MemoryError', 'Cannot allocate'))
    assert rows[0]['J'] == rows[2]['J'] > 0


@pytest.mark.parametrize('command', [['info'], ['compare'], ['plot'], ['play'],
                                     ['replay', '--node', 'plant']])
def test_a_damaged_bag_is_one_line_for_every_command(tmp_path, capsys, command):
    from quad_ftc_ros.cli import main

    bag = tmp_path / 'bag'
    bag.mkdir()
    (bag / 'bag.mcap').write_bytes(b'\x00' * 64)
    (bag / 'metadata.yaml').write_text('rosbag2_bagfile_information: 3\n')
    args = [command[0], str(bag), *command[1:]]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f'quad-ftc {command[0]}: error: {bag}') and err.count('\n') == 1, err
