"""The estimator examples, taken as the docs' walkthroughs say: the commands of "Write a fault
estimator" (docs/ESTIMATORS.md) and "Write a state estimator" (docs/STATE_ESTIMATION.md) run as
written, from a folder holding a copy of examples/ (.venv/bin/ is this venv's bin/), each
package installed as a user would (not editable) and uninstalled after."""

from __future__ import annotations

import importlib
from pathlib import Path
import re
import shlex
import shutil
import subprocess
import sys

import pytest

from quad_ftc_ros.core.estimators import registry as fault_registry
from quad_ftc_ros.core.state_estimators import registry as state_registry

REPO = Path(__file__).resolve().parents[2]


def walkthrough(doc: str, title: str) -> list[str]:
    """The command lines of the last code block of a doc's section."""
    text = (REPO / 'docs' / doc).read_text()
    section = text.split(f'\n## {title}\n', 1)[1].split('\n## ', 1)[0]
    return re.findall(r'```\n(.*?)```', section, re.S)[-1].strip().splitlines()


def run_as_written(commands: list[str], folder: Path) -> list[str]:
    """Each command run from ``folder``; every one must exit 0. Their outputs."""
    bin_dir = str(Path(sys.executable).parent) + '/'
    outputs = []
    for command in commands:
        argv = shlex.split(command.replace('.venv/bin/', bin_dir))
        done = subprocess.run(argv, capture_output=True, text=True, cwd=folder, timeout=600)
        assert done.returncode == 0, (command, done.stdout[-2000:], done.stderr[-2000:])
        outputs.append(done.stdout)
    return outputs


@pytest.fixture
def examples(tmp_path) -> Path:
    """A folder with a copy of examples/ (so that building leaves nothing in the repository)."""
    shutil.copytree(REPO / 'examples', tmp_path / 'examples',
                    ignore=shutil.ignore_patterns('__pycache__', '*.egg-info', 'build'))
    return tmp_path


def uninstall(distribution: str) -> None:
    subprocess.run([sys.executable, '-m', 'pip', 'uninstall', '-y', '--quiet', distribution],
                   capture_output=True, timeout=300)
    importlib.invalidate_caches()
    fault_registry.ESTIMATORS.cache_clear()
    state_registry.STATE_ESTIMATORS.cache_clear()


def installed_and_flown(doc: str, title: str, package: str, folder: Path) -> list[str]:
    """The walkthrough's commands run as written (the first installs ``package`` from
    examples/), the package uninstalled after: the outputs of the sim, run and compare."""
    commands = walkthrough(doc, title)
    assert commands[0] == f'.venv/bin/pip install examples/{package}'
    try:
        _, *outputs = run_as_written(commands, folder)
    finally:
        uninstall(package.replace('_', '-'))
    return outputs


def table_row(output: str, *cells: str) -> list[str]:
    """The row of a printed table that begins with ``cells``."""
    for line in output.splitlines():
        if line.split()[:len(cells)] == list(cells):
            return line.split()
    raise AssertionError(f'no row {cells} in:\n{output}')


def test_the_fault_estimator_example_installs_and_flies_as_its_walkthrough_says(examples):
    sim, run, compare = installed_and_flown('ESTIMATORS.md', 'Write a fault estimator',
                                            'quad_ftc_residual_fdi', examples)
    # rotor 1 loses 30 % at 1 s: found, isolated, no false alarm, k_hat converged
    estimation = sim.split('fault estimation (residual)', 1)[1]
    assert re.search(r'isolation\s+yes', estimation) and re.search(r'false alarm\s+no', estimation)
    k_error = float(re.search(r'k_hat error, last 2 s \(RMS\)\s+(\S+)', estimation).group(1))
    assert k_error < 0.01, estimation
    assert 'fault estimation (residual), from the bag' in run
    assert re.search(r'isolation\s+yes', run.split('from the bag', 2)[-1]), run
    for name in ('residual', 'ekf', 'mm'):
        row = table_row(compare, name, 'hover_fault')
        assert row[3:6] == ['yes', 'right', 'no'], row         # isolated, kind, no false alarm
    assert table_row(compare, 'oracle', '4000')[-1] == '1.00'      # the cost's baseline


def test_the_state_estimator_example_installs_and_flies_as_its_walkthrough_says(examples):
    sim, run, compare = installed_and_flown('STATE_ESTIMATION.md', 'Write a state estimator',
                                            'quad_ftc_complementary', examples)
    estimation = sim.split('state estimation (complementary)', 1)[1]
    position = re.search(r'position error RMS / peak \[mm\]\s+(.*)', estimation).group(1)
    rms = [float(v) for v in position.split('/')[0].split()]
    assert max(rms) < 2.0, position                 # millimetres, on 1 mm mocap noise
    assert re.search(r'stale \(fallback flown\)\s+0\.000 s', estimation)
    assert 'state estimation (complementary), from the bag' in run
    row = table_row(compare, 'complementary', 'hover_fault_suite')
    assert float(row[2]) < 2.0 and row[-2:] == ['none', '0.000'], row
    table_row(compare, 'ekf', 'hover_fault_suite')
