"""A ROS 2 workspace build: `colcon build` lays out what `ros2 run` and ament_index expect."""

from __future__ import annotations

import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

from quad_ftc_ros.ros import graph
from test.conftest import REPO

# What a clone into src/ holds that a build does not need (or must not see).
NOT_SOURCE = shutil.ignore_patterns('.git', '.venv', 'bags', 'build', 'install', 'log',
                                    '__pycache__', '*.egg-info', '.pytest_cache')


def environment() -> dict[str, str]:
    """This venv's commands first; no bootstrap guard inherited, so each Python sets up ROS."""
    env = {k: v for k, v in os.environ.items()
           if k not in ('_ROS_WHEELS_BOOTSTRAP_COMPLETE', 'AMENT_PREFIX_PATH', 'PYTHONPATH')}
    env['PATH'] = f'{Path(sys.executable).parent}{os.pathsep}{env.get("PATH", "")}'
    return env


@pytest.fixture(scope='module')
def workspace(tmp_path_factory) -> Path:
    """A fresh workspace with this package under src/, built by colcon."""
    ws = tmp_path_factory.mktemp('ws')
    shutil.copytree(REPO, ws / 'src' / graph.PACKAGE, ignore=NOT_SOURCE)
    done = subprocess.run(['colcon', 'build'], cwd=ws, env=environment(), capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f'Finished <<< {graph.PACKAGE}' in done.stdout
    # one package: the plug-in packages under examples/ and test/plugins/ are COLCON_IGNOREd
    assert done.stdout.count('Starting >>> ') == 1, done.stdout
    return ws


def in_workspace(ws: Path, command: str) -> subprocess.CompletedProcess:
    """``command`` in bash after ``source install/setup.bash``, run from /."""
    return subprocess.run(['bash', '-c', f'source {ws}/install/setup.bash && {command}'],
                          cwd='/', env=environment(), capture_output=True, text=True, timeout=120)


def test_colcon_installs_every_node_where_ros2_run_looks(workspace):
    lib = workspace / 'install' / graph.PACKAGE / 'lib' / graph.PACKAGE
    for spec in graph.NODES:
        assert (lib / spec.name).is_file() and os.access(lib / spec.name, os.X_OK), spec.name
    share = workspace / 'install' / graph.PACKAGE / 'share' / graph.PACKAGE
    assert (share / 'package.xml').is_file()
    assert (share / 'msg_configs' / 'controllers' / 'ftsmc.yaml').is_file()


def test_the_sourced_workspace_finds_the_package_and_runs_a_node(workspace):
    done = in_workspace(workspace, 'python -c "'
                        'from ament_index_python.packages import get_package_prefix as prefix; '
                        'import quad_ftc_ros; '
                        f"print(prefix('{graph.PACKAGE}')); print(quad_ftc_ros.__file__)\"")
    assert done.returncode == 0, done.stderr
    prefix, module = done.stdout.split()
    assert Path(prefix) == workspace / 'install' / graph.PACKAGE
    assert module.startswith(prefix)              # the installed copy, not the checkout
    # what `ros2 run quad_ftc_ros plant` runs: <prefix>/lib/<package>/<executable>
    run = in_workspace(workspace, f'{prefix}/lib/{graph.PACKAGE}/plant --ros-args '
                                  '-p startup_timeout:=1.0')
    output = run.stdout + run.stderr
    assert 'lockstep plant: 4000 steps of 5 ms' in output
    assert run.returncode == 1 and 'startup: /quad/thrust_applied has no publisher' in output
