"""The entry script as a user drives it: Ctrl-C, two runs at once, bad input."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest

from quad_ftc_ros.bags.reader import describe, read_bag
from quad_ftc_ros.ros.topics import PER_STEP_TOPICS
from test.conftest import processes_on_domain, wait_for_bytes

SHORT = '''\
name: short
duration: {duration}
control_rate: 200.0
reference: {{x: 1.0, y: -1.0, z: 0.5, yaw: 0.2}}
faults:
  - {{rotor: 2, k: 0.8, start: 0.5}}
delays: table1
'''


def start_run(*args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def domain_of(proc: subprocess.Popen) -> int:
    first = proc.stdout.readline()
    match = re.search(r'ROS_DOMAIN_ID=(\d+)', first)
    assert match, first
    return int(match.group(1))


def mcap_counts(bag) -> dict[str, int]:
    counts: dict[str, int] = {}
    with open(next(bag.glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, _ in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def test_sigint_mid_run_leaves_a_readable_bag_and_no_process(tmp_path):
    bag = tmp_path / 'interrupted'
    proc = start_run('paper_fig4_dsf', '--bag', str(bag))
    domain = domain_of(proc)
    # A tenth of the run on the disk: the loop runs, well inside the 20 s scenario.
    wait_for_bytes(proc, bag, 1_000_000, lambda: ''.join(proc.communicate()))
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert 'interrupted' in err
    data = read_bag(bag)
    counts = {t: len(data[t]) for t in PER_STEP_TOPICS}
    assert 0 < counts['/quad/odom'] < 4000
    assert mcap_counts(bag) == {t: n for t, n in data.counts().items() if n}
    assert 'Complete:     no' in describe(bag)
    time.sleep(0.5)
    assert processes_on_domain(domain) == []


def test_two_runs_at_once_do_not_see_each_other(tmp_path):
    scenario = tmp_path / 'short.yaml'
    scenario.write_text(SHORT.format(duration=2.0))
    runs = [start_run(str(scenario), '--bag', str(tmp_path / f'bag{i}')) for i in range(2)]
    domains = [domain_of(proc) for proc in runs]
    assert domains[0] != domains[1]
    for proc in runs:
        out, err = proc.communicate(timeout=180)
        assert proc.returncode == 0, out + err
    for i in range(2):
        counts = read_bag(tmp_path / f'bag{i}').counts()
        assert all(counts[t] == 400 for t in PER_STEP_TOPICS), counts


@pytest.mark.parametrize('args, message', [
    (['no_such_scenario'], 'no such scenario'),
    (['nominal', '--bag', '{existing}'], 'already exists'),
    (['nominal', '--live', '70000'], '--live 70000: a port is 1..65535'),
])
def test_bad_input_exits_2_with_one_line_and_starts_nothing(tmp_path, args, message):
    existing = tmp_path / 'existing'
    existing.mkdir()
    args = [a.format(existing=existing) for a in args]
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', *args],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert 'ROS_DOMAIN_ID' not in done.stdout        # no node was started


def test_realtime_run_records_every_message_on_the_wall_clock(tmp_path):
    scenario = tmp_path / 'short.yaml'
    scenario.write_text(SHORT.format(duration=1.0))
    bag = tmp_path / 'rt'
    done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', str(scenario),
                           '--realtime', '--bag', str(bag)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    data = read_bag(bag)
    assert len(data['/clock']) == 0                       # no sim time on the wall clock
    odom = data['/quad/odom']
    for topic in PER_STEP_TOPICS[1:]:
        assert len(data[topic]) == 200, topic
    # Stamped on the period grid, and paced by the wall clock: received over at least the 199
    # periods between the first and the last (a starved machine may take longer, never less).
    assert set(np.diff(odom.stamp_ns)) == {5_000_000}
    assert (odom.log_ns[-1] - odom.log_ns[0]) / 1e9 > 0.9 * 199 * 0.005
    assert odom.log_ns[0] > 1_600_000_000 * 10**9         # receive time, epoch ns
    assert 'x settling 2% [s]' in done.stdout
