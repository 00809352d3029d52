"""`pip install .` gives the layout `ros2 run` reads, and the bundled files are found by name."""

from __future__ import annotations

import os
from pathlib import Path
import site
import subprocess
import sys
import sysconfig

import pytest

from quad_ftc_ros.ros import graph
from test.conftest import REPO

NODES = [spec.name for spec in graph.NODES]


@pytest.fixture(scope='module')
def installed_prefix(tmp_path_factory):
    """A new venv with the package installed (not editable); ROS and numpy from this venv."""
    prefix = tmp_path_factory.mktemp('install') / 'venv'
    subprocess.run([sys.executable, '-m', 'venv', '--without-pip', str(prefix)], check=True)
    purelib = Path(sysconfig.get_paths(vars={'base': str(prefix),
                                             'platbase': str(prefix)})['purelib'])
    # Reuse this venv's dependencies, processing their .pth files (the ROS bootstrap) too.
    (purelib / 'deps.pth').write_text(
        f'import site; site.addsitedir({site.getsitepackages()[0]!r})\n')
    env = {k: v for k, v in os.environ.items() if k != '_ROS_WHEELS_BOOTSTRAP_COMPLETE'}
    wheels = prefix.parent / 'wheels'
    subprocess.run([sys.executable, '-m', 'pip', 'wheel', '--quiet', '--no-deps',
                    '--wheel-dir', str(wheels), str(REPO)],
                   check=True, env=env, capture_output=True, timeout=300)
    subprocess.run([sys.executable, '-m', 'pip', '--python', str(prefix / 'bin' / 'python'),
                    'install', '--quiet', '--no-deps', *map(str, wheels.glob('*.whl'))],
                   check=True, env=env, capture_output=True, timeout=300)
    return prefix


def clean_env(prefix: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ('_ROS_WHEELS_BOOTSTRAP_COMPLETE', 'VIRTUAL_ENV', 'PYTHONPATH')}
    env['AMENT_PREFIX_PATH'] = str(prefix)
    return env


def test_ament_index_finds_the_package_and_its_executables(installed_prefix):
    code = ('from ament_index_python.packages import get_package_prefix, '
            'get_package_share_directory\n'
            "print(get_package_prefix('quad_ftc_ros'))\n"
            "print(get_package_share_directory('quad_ftc_ros'))\n")
    done = subprocess.run([str(installed_prefix / 'bin' / 'python'), '-c', code],
                          env=clean_env(installed_prefix), capture_output=True, text=True,
                          timeout=60, cwd='/')
    assert done.returncode == 0, done.stderr
    prefix, share = done.stdout.split()
    assert Path(prefix) == installed_prefix
    assert (Path(share) / 'package.xml').is_file()
    assert (Path(share) / 'msg_configs' / 'vehicles' / 'os4.yaml').is_file()
    assert (Path(share) / 'msg_configs' / 'scenarios' / 'paper_fig4_dsf.yaml').is_file()
    for node in NODES:
        executable = Path(prefix) / 'lib' / 'quad_ftc_ros' / node
        assert executable.is_file() and os.access(executable, os.X_OK), node


def test_plant_starts_as_ros2_run_would(installed_prefix):
    executable = installed_prefix / 'lib' / 'quad_ftc_ros' / 'plant'
    done = subprocess.run([str(executable), '--ros-args', '-p', 'startup_timeout:=1.0'],
                          env=clean_env(installed_prefix), capture_output=True, text=True,
                          timeout=60, cwd='/')
    output = done.stdout + done.stderr
    assert 'lockstep plant: 4000 steps of 5 ms' in output
    assert done.returncode == 1
    assert 'startup: /quad/thrust_applied has no publisher after 1 s' in output
    imported = subprocess.run(
        [str(installed_prefix / 'bin' / 'python'), '-c',
         'import quad_ftc_ros; print(quad_ftc_ros.__file__)'],
        env=clean_env(installed_prefix), capture_output=True, text=True, timeout=60, cwd='/')
    assert str(installed_prefix) in imported.stdout     # the installed copy, not the checkout


def test_installed_cli_finds_bundled_scenarios_by_name(installed_prefix):
    env = clean_env(installed_prefix)
    env.pop('AMENT_PREFIX_PATH')
    done = subprocess.run([str(installed_prefix / 'bin' / 'quad-ftc'), 'sim', 'nominal'],
                          env=env, capture_output=True, text=True, timeout=120, cwd='/')
    assert done.returncode == 0, done.stderr
    assert 'x settling 2% [s]' in done.stdout
