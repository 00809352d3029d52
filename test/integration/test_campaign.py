"""Campaigns on real Dask: a LocalCluster, a `dask scheduler` with two `dask worker`s on
127.0.0.1, a worker killed mid-campaign, a campaign killed and resumed, and every row equal to
the run done alone."""

from __future__ import annotations

import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest
import yaml

from quad_ftc_ros.campaigns.engine import campaign_row, results_dir
from quad_ftc_ros.campaigns.spec import load_campaign
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.scenario import load_scenario

DASK = Path(sys.executable).parent / 'dask'

SMALL = '''\
name: small
base: paper_fig4_dsf
set: {duration: 3.0, sensors.noise.x: 0.01}
grid:
  faults.0.k: [1.0, 0.7]
  controller.name: [ftsmc, aftsmc]
random:
  n: 3
  seed: 4
  vary:
    plant.mass: {uniform: [0.6, 0.7]}
    faults.0.rotor: {choice: [1, 2, 3, 4]}
'''

# 24 runs of 8 s, one per task: long enough to kill something while it runs.
LONG = '''\
name: long
base: paper_fig4_dsf
set: {duration: 8.0}
grid:
  faults.0.k: [1.0, 0.9, 0.8, 0.75, 0.7, 0.65]
  faults.0.rotor: [1, 2, 3, 4]
'''


def cli(*args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', *args],
                          capture_output=True, text=True, timeout=kwargs.pop('timeout', 300),
                          **kwargs)


def rows(out: Path) -> dict[str, dict]:
    table = pq.read_table(results_dir(out)).to_pydict()
    ids = table['run_id']
    assert len(ids) == len(set(ids)), 'a run appears twice'
    return {run_id: {k: v[i] for k, v in table.items()} for i, run_id in enumerate(ids)}


def start(*command: str) -> subprocess.Popen:
    """A process in its own session (so it and its children can be killed together)."""
    return subprocess.Popen(list(command), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)


def kill(process: subprocess.Popen) -> None:
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGKILL)
    process.wait(timeout=30)


def wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        time.sleep(0.1)


@pytest.fixture
def campaign_file(tmp_path):
    def write(text: str) -> Path:
        path = tmp_path / f'{yaml.safe_load(text)["name"]}.yaml'
        path.write_text(text)
        return path
    return write


@pytest.fixture
def scheduler(tmp_path):
    """A `dask scheduler` on 127.0.0.1 and a function starting `dask worker`s on it."""
    address_file = tmp_path / 'scheduler.json'
    processes = [start(str(DASK), 'scheduler', '--host', '127.0.0.1', '--port', '0',
                       '--no-dashboard', '--scheduler-file', str(address_file))]

    def worker() -> subprocess.Popen:
        process = start(str(DASK), 'worker', '--scheduler-file', str(address_file),
                        '--nthreads', '1', '--nworkers', '1', '--no-dashboard',
                        '--host', '127.0.0.1')
        processes.append(process)
        return process

    wait_for(address_file.exists, 30, 'the scheduler file')
    wait_for(lambda: '"address"' in address_file.read_text(), 30, 'the scheduler address')
    address = yaml.safe_load(address_file.read_text())['address']
    assert address.startswith('tcp://127.0.0.1:')
    yield address, worker
    for process in reversed(processes):
        kill(process)


def worker_count(address: str) -> int:
    from distributed import Client
    with Client(address, timeout=10) as client:
        return len(client.scheduler_info()['workers'])


def test_a_local_campaign_equals_each_run_alone_and_round_trips_its_scenarios(
        campaign_file, tmp_path):
    path = campaign_file(SMALL)
    out = tmp_path / 'out'
    done = cli('campaign', str(path), '--out', str(out), '--workers', '2')
    assert done.returncode == 0, done.stdout + done.stderr
    assert '12 runs on 2 workers' in done.stdout and 'median J' in done.stdout
    assert 'campaign small: 12/12 runs' in done.stderr and 'runs/s' in done.stderr
    scratch = done.stdout.split("Dask's scratch space: ")[1].split('\n')[0]
    assert Path(scratch).is_dir(), done.stdout          # named, and where it is
    got = rows(out)
    campaign = load_campaign(str(path))
    assert set(got) == {run.run_id for run in campaign.runs()}
    for run in campaign.runs():
        assert got[run.run_id]['plant.mass'] == run.values['plant.mass']
        assert got[run.run_id]['controller.name'] == run.values['controller.name']
    for run_id in ('c0r0', 'c3r2'):
        printed = cli('campaign', str(path), '--out', str(out), '--scenario', run_id)
        assert printed.returncode == 0, printed.stderr
        scenario_file = tmp_path / f'{run_id}.yaml'
        scenario_file.write_text(printed.stdout)
        alone = campaign_row(simulate(load_scenario(str(scenario_file))))
        for key, value in alone.items():
            if isinstance(value, float) and not math.isfinite(value):
                assert not math.isfinite(got[run_id][key]), key
            elif isinstance(value, str) or value is None:   # status, error; no estimator
                assert got[run_id][key] == value, key
            else:
                assert got[run_id][key] == pytest.approx(value, rel=1e-9, abs=1e-12), key
        sim = cli('sim', str(scenario_file))
        assert sim.returncode == 0 and 'settling' in sim.stdout, sim.stderr
    plotted = cli('plot', str(out))
    assert plotted.returncode == 0, plotted.stderr
    assert (out / 'figures' / 'small_tracks_map.png').stat().st_size > 10_000
    assert (out / 'figures' / 'small_distributions.png').stat().st_size > 10_000
    again = cli('campaign', str(path), '--out', str(out))
    assert again.returncode == 2 and 'pass --resume' in again.stderr
    resumed = cli('campaign', str(path), '--out', str(out), '--resume')
    assert resumed.returncode == 0 and 'nothing to do: all 12 runs' in resumed.stdout
    other = campaign_file(SMALL.replace('n: 3', 'n: 4'))
    refused = cli('campaign', str(other), '--out', str(out), '--resume')
    assert refused.returncode == 2
    assert len(refused.stderr.strip().splitlines()) == 1
    assert "holds the results of campaign 'small'" in refused.stderr


def test_a_campaign_runs_on_a_dask_scheduler_with_two_workers(campaign_file, tmp_path,
                                                             scheduler):
    address, worker = scheduler
    worker(), worker()
    wait_for(lambda: worker_count(address) == 2, 60, 'two workers')
    out = tmp_path / 'out'
    done = cli('campaign', str(campaign_file(SMALL)), '--out', str(out), '--scheduler', address)
    assert done.returncode == 0, done.stdout + done.stderr
    assert '12 runs on 2 workers' in done.stdout
    assert len(rows(out)) == 12


def test_a_worker_killed_mid_campaign_still_gives_every_row_once(campaign_file, tmp_path,
                                                                  scheduler):
    address, worker = scheduler
    doomed, _ = worker(), worker()
    wait_for(lambda: worker_count(address) == 2, 60, 'two workers')
    out = tmp_path / 'out'
    run = start(sys.executable, '-m', 'quad_ftc_ros.cli', 'campaign',
                str(campaign_file(LONG)), '--out', str(out), '--scheduler', address,
                '--chunk', '1')
    wait_for(lambda: len(list(results_dir(out).glob('*.parquet'))) >= 2, 120, 'two parts')
    kill(doomed)
    parts_at_the_kill = len(list(results_dir(out).glob('*.parquet')))
    worker()                      # a worker that joins mid-campaign takes its share too
    output, _ = run.communicate(timeout=300)
    assert run.returncode == 0, output
    assert parts_at_the_kill < 24                     # it was killed mid-way...
    got = rows(out)                                   # ...and yet every row, exactly once
    assert set(got) == {run.run_id for run in load_campaign(str(tmp_path / 'long.yaml')).runs()}


def test_resume_after_a_killed_campaign_computes_only_what_was_missing(campaign_file,
                                                                       tmp_path):
    path = campaign_file(LONG)
    out = tmp_path / 'out'
    run = start(sys.executable, '-m', 'quad_ftc_ros.cli', 'campaign', str(path), '--out',
                str(out), '--workers', '2', '--chunk', '1')
    wait_for(lambda: len(list(results_dir(out).glob('*.parquet'))) >= 3, 120, 'three parts')
    kill(run)                           # the campaign and its local workers, at once
    kept = {p.name for p in results_dir(out).glob('*.parquet')}
    before = set(rows(out))
    assert 3 <= len(before) < 24
    resumed = cli('campaign', str(path), '--out', str(out), '--resume', '--workers', '2')
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert f'{24 - len(before)} runs on 2 workers' in resumed.stdout
    assert f'{len(before)} already there' in resumed.stdout
    assert kept <= {p.name for p in results_dir(out).glob('*.parquet')}
    assert len(rows(out)) == 24


def test_an_unreachable_scheduler_is_one_line_within_the_timeout(campaign_file, tmp_path):
    started = time.monotonic()
    done = cli('campaign', str(campaign_file(SMALL)), '--out', str(tmp_path / 'out'),
               '--scheduler', 'tcp://127.0.0.1:9', timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and 'cannot reach a Dask scheduler' in lines[0], done.stderr
    assert 'tcp://127.0.0.1:9' in lines[0]
    assert time.monotonic() - started < 60


def test_the_tasks_data_goes_to_the_workers_task_by_task_not_as_one_large_graph():
    """Eight tasks of 2 MB each: one graph of them all would be 16 MB, which Dask warns
    about (a campaign's thousands of scenarios made one of 10 MB); sent one by one, none is
    near its threshold, and every task's value still comes back under its index."""
    import warnings

    from quad_ftc_ros.evaluation.executor import as_finished, local_client

    tasks = [bytes([i]) * 2_000_000 for i in range(8)]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        got = dict(as_finished(local_client(2), bytes.hex, tasks))
    assert not [w for w in caught if 'large graph' in str(w.message)]
    assert sorted(got) == list(range(8))
    assert all(got[i][:2] == f'{i:02x}' and len(got[i]) == 4_000_000 for i in range(8))
