"""The README's own commands, taken from its text: the test command is what CI runs, and the
main job's command runs the paper scenario as written (the plug-in section's commands are run by
test_controllers)."""

from __future__ import annotations

from pathlib import Path
import re
import shlex
import subprocess
import sys

from test.conftest import REPO

BIN = str(Path(sys.executable).parent) + '/'


def setup_commands() -> list[str]:
    text = (REPO / 'README.md').read_text()
    section = text.split('\n## Set up and run\n', 1)[1].split('\n## ', 1)[0]
    return [block.strip() for block in re.findall(r'```\n(.*?)```', section, re.S)]


def test_the_readme_has_two_set_up_commands_and_ci_runs_the_second():
    run, tests = setup_commands()
    ci = (REPO / '.ci' / 'run').read_text()
    assert tests in ci.splitlines(), ci
    assert run.startswith('python3 -m venv .venv && ') and tests.startswith(
        'python3 -m venv .venv && ')
    assert tests.endswith(".venv/bin/python -m pytest -q")


def test_the_main_job_runs_as_the_readme_writes_it(tmp_path):
    run, _ = setup_commands()
    job = run.split(' && ')[-1]
    assert job == '.venv/bin/quad-ftc run paper_fig4_dsf'
    done = subprocess.run(shlex.split(job.replace('.venv/bin/', BIN)), capture_output=True,
                          text=True, cwd=tmp_path, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    assert re.search(r'bag: bags/paper_fig4_dsf-\d{8}-\d{6} \(28400 messages', done.stdout), \
        done.stdout
    assert done.stderr == ''
