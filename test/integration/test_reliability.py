"""Bad input, failures injected into real runs, and a soak: one line, no hang, nothing lost."""

from __future__ import annotations

import itertools
import os
from pathlib import Path
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from quad_ftc_ros.bags.reader import describe, read_bag
from quad_ftc_ros.core.closed_loop import simulate
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.run.processes import COMPOSED
from quad_ftc_ros.ros.run.shm import zombie_files
from quad_ftc_ros.ros.topics import PER_STEP_TOPICS
from test.conftest import (
    own_shm_removed,
    parameter_client,
    processes_on_domain,
    REPO,
    ShmWatch,
    spin_until,
    stop_process,
    wait_for_bytes,
)
from test.unit.test_scenario import BAD as BAD_SCENARIOS
from test.unit.test_scenario import GOOD

CLI = [sys.executable, '-m', 'quad_ftc_ros.cli']
SHORT = ('name: short\nduration: {duration}\nreference: {{x: 1.0, y: -1.0}}\n'
         'faults: [{{rotor: 1, k: 0.8, start: 0.3}}]\ndelays: table1\n')


# --- bad input: files and ROS parameters ---------------------------------------------------

def config_case(file: str, old: str, new: str):
    return ('config', file, old, new)


FILE_CASES = {
    **{f'scenario: {name}': ('scenario', text, key) for name, text, key, _ in BAD_SCENARIOS},
    'scenario: empty file': ('scenario', '', 'file is empty'),
    'scenario: not YAML': ('scenario', 'name: [x\n', 'not valid YAML'),
    'scenario: a list': ('scenario', '- 1\n', 'expected a mapping'),
    'vehicle: negative mass': config_case('vehicles/os4.yaml', 'mass: 0.65', 'mass: -0.65'),
    'vehicle: unknown key': config_case('vehicles/os4.yaml', 'mass: 0.65', 'wingspan: 0.65'),
    'vehicle: text for a number': config_case('vehicles/os4.yaml', 'max: 2.54', 'max: lots'),
    'vehicle: bool for a flag': config_case('vehicles/os4.yaml', 'enabled: false',
                                            'enabled: 3'),
    'vehicle: zero substeps': config_case('vehicles/os4.yaml', 'substeps: 5', 'substeps: 0'),
    'vehicle: three rotors': config_case('vehicles/os4.yaml',
                                         "  - {position: [0.0, 0.23, 0.0], spin: cw}", ''),
    'vehicle: rotors off the centre': config_case(
        'vehicles/os4.yaml', "[0.0, -0.23, 0.0], spin: cw}", "[0.46, 0.0, 0.0], spin: cw}"),
    'ftsmc: unknown channel': config_case('controllers/ftsmc.yaml', 'yaw:', 'yawn:'),
    'ftsmc: zero boundary': config_case('controllers/ftsmc.yaml', 'boundary: 2.0',
                                        'boundary: 0'),
    'ftsmc: negative gain': config_case('controllers/ftsmc.yaml', 'lam: 4.0', 'lam: -4.0'),
    'ftsmc: bad switching': config_case('controllers/ftsmc.yaml', 'switching: sat',
                                        'switching: tanh'),
    'ftsmc: tilt beyond 90 deg': config_case('controllers/ftsmc.yaml', 'max_tilt: 0.4363',
                                             'max_tilt: 2.0'),
}


@pytest.mark.parametrize('case', sorted(FILE_CASES))
def test_bad_file_exits_2_with_one_line_and_starts_no_node(tmp_path, case):
    spec = FILE_CASES[case]
    env = dict(os.environ)
    scenario = tmp_path / 'scenario.yaml'
    if spec[0] == 'scenario':
        scenario.write_text(spec[1])
        expected = str(scenario)
    else:
        _, file, old, new = spec
        scenario.write_text(GOOD)
        configs = tmp_path / 'msg_configs'
        shutil.copytree(REPO / 'msg_configs', configs)
        text = (configs / file).read_text()
        assert old in text, f'{file} has no {old!r}'
        (configs / file).write_text(text.replace(old, new, 1))
        env['QUAD_FTC_CONFIG_DIR'] = str(configs)
        expected = str(configs / file)
    done = subprocess.run(CLI + ['run', str(scenario), '--bag', str(tmp_path / 'bag')],
                          capture_output=True, text=True, timeout=60, env=env)
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('quad-ftc run: error: '), done.stderr
    assert expected in lines[0]
    assert 'ROS_DOMAIN_ID' not in done.stdout and not (tmp_path / 'bag').exists()


@pytest.mark.parametrize('args, message', [
    (['--bag', '{existing}'], 'already exists'),
    (['--step-timeout', '0'], '--step-timeout 0.0: must be > 0 s'),
    (['--bag', '{existing}/x', 'no_such.yaml'], 'cannot read file'),
], ids=['bag exists', 'zero watchdog', 'missing file'])
def test_bad_command_line_exits_2(tmp_path, args, message):
    existing = tmp_path / 'existing'
    existing.mkdir()
    scenario = tmp_path / 'scenario.yaml'
    scenario.write_text(GOOD)
    args = [a.format(existing=existing) for a in args]
    positional = [a for a in args if a.endswith('.yaml')] or [str(scenario)]
    options = [a for a in args if not a.endswith('.yaml')]
    done = subprocess.run(CLI + ['run', *positional, *options], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and 'ROS_DOMAIN_ID' not in done.stdout


NODE_CASES = {
    'delay: negative delay': ('delay', ['-p', 'delay.x:=-0.1'],
                              'delay.x: must be within [0, inf], got -0.1'),
    'delay: text for a delay': ('delay', ['-p', 'delay.x:=abc'], "'delay.x'"),
    'controller: zero boundary': ('smc_controller', ['-p', 'ftsmc.z.boundary:=0.0'],
                                  'ftsmc.z.boundary: must be > 0'),
    'controller: unknown law': ('smc_controller', ['-p', 'controller:=pid'],
                                "controller: 'pid': unknown controller (known: ftsmc, lqr"),
    'controller: bad lqr weight': ('smc_controller', ['-p', 'controller:=lqr',
                                                      '-p', 'lqr.r.u1:=0.0'],
                                   'lqr.r.u1: must be > 0'),
    'controller: negative mass': ('smc_controller', ['-p', 'vehicle.mass:=-1.0'],
                                  'vehicle.mass: must be within [0, inf], got -1.0'),
    'controller: zero mass': ('smc_controller', ['-p', 'vehicle.mass:=0.0'],
                              'vehicle.mass: must be > 0'),
    'fault_injector: rotor 9': ('fault_injector', ['-p', 'faults:="[{rotor: 9, k: 0.5}]"'],
                                'faults[0].rotor: must be an integer 1..4'),
    'fault_injector: not YAML': ('fault_injector', ['-p', 'faults:="[{rotor"'],
                                 'faults: not valid YAML'),
    'plant: 11 initial states': ('plant', ['-p', f'initial_state:={[0.0] * 11}'],
                                 'initial_state: expected 12 values'),
    'recorder: no bag path': ('recorder', [], 'bag_path: must name the bag folder'),
}
MODULES = {spec.name: spec.module for spec in graph.NODES}


@pytest.mark.parametrize('case', sorted(NODE_CASES))
def test_bad_ros_parameter_stops_the_node_before_it_starts(case):
    node, args, message = NODE_CASES[case]
    done = subprocess.run([sys.executable, '-m', MODULES[node], '--ros-args', *args],
                          capture_output=True, text=True, timeout=60)
    output = done.stdout + done.stderr
    errors = [line for line in output.splitlines() if ' error: ' in line]
    assert done.returncode == 2, output
    assert len(errors) == 1 and errors[0].startswith(f'[{node}] error: '), output
    assert message in errors[0] and 'Traceback' not in output
    assert '[INFO]' not in output          # it never got as far as its start-up line


def test_parameter_changes_at_run_time_are_checked(start_node, ros):
    start_node(MODULES['smc_controller'])
    start_node(MODULES['delay'])
    node = ros.create_node('param_probe')
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    def set_on(target, name, value):
        client = parameter_client(node, executor, target)
        future = client.set_parameters([Parameter(name, value=value)])
        assert spin_until(executor, future.done, 10.0)
        return future.result().results[0]

    try:
        refused = set_on('smc_controller', 'ftsmc.z.boundary', 0.0)    # in range, but > 0
        assert not refused.successful and 'ftsmc.z.boundary: must be > 0' in refused.reason
        assert set_on('smc_controller', 'ftsmc.z.lam', 2.5).successful
        assert set_on('smc_controller', 'reference.x', 5.0).successful
        refused = set_on('delay', 'delay.y', -0.2)               # refused by its range
        assert set_on('delay', 'delay.y', 0.2).successful
    finally:
        executor.shutdown()
        node.destroy_node()


# --- failures injected into real runs ------------------------------------------------------

class Run:
    """`quad-ftc run` in the background, its output lines time-stamped as they come."""

    started: list['Run'] = []

    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen(CLI + ['run', *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        Run.started.append(self)
        self.lines: list[tuple[float, str]] = []
        self.errors: list[str] = []          # stderr's lines alone
        self.threads = [threading.Thread(target=self._read, args=(s, into), daemon=True)
                        for s, into in ((self.proc.stdout, None), (self.proc.stderr, self.errors))]
        for thread in self.threads:
            thread.start()
        deadline = time.monotonic() + 30
        while not self.domain:
            assert time.monotonic() < deadline and self.proc.poll() is None, self.text()
            time.sleep(0.05)

    def _read(self, stream, into: list[str] | None) -> None:
        for line in stream:
            self.lines.append((time.monotonic(), line.rstrip()))
            if into is not None:
                into.append(line.rstrip())

    @property
    def domain(self) -> int | None:
        for _, line in self.lines:
            match = re.search(r'ROS_DOMAIN_ID=(\d+)', line)
            if match:
                return int(match.group(1))
        return None

    def text(self) -> str:
        return '\n'.join(line for _, line in self.lines)

    def when(self, pattern: str) -> float | None:
        return next((t for t, line in self.lines if pattern in line), None)

    def pid_of(self, module: str) -> int:
        for pid in processes_on_domain(self.domain):
            try:
                if module in Path(f'/proc/{pid}/cmdline').read_text():
                    return pid
            except OSError:
                continue
        raise AssertionError(f'no {module} process on domain {self.domain}')

    def wait(self, timeout: float = 90.0) -> int:
        self.proc.wait(timeout=timeout)
        for thread in self.threads:
            thread.join(timeout=5)
        return self.proc.returncode


@pytest.fixture(autouse=True)
def stop_leftover_runs():
    """A test that fails half-way still stops its run (SIGINT, as Ctrl-C would)."""
    yield
    while Run.started:
        stop_process(Run.started.pop().proc)


def assert_named(run: Run) -> None:
    """Every line the user reads on stderr says who speaks: the command, or (indented, the
    last lines of a failed node's log) the node."""
    nodes = '|'.join([*MODULES, COMPOSED])
    for line in run.errors:
        assert re.match(rf'quad-ftc run: |  ({nodes}): ', line), '\n'.join(run.errors)


def assert_clean(run: Run, bag: Path, *, complete: bool) -> None:
    """Both readers open the bag, info says whether it is complete, nothing is left behind,
    and every error line was named."""
    assert_named(run)
    data = read_bag(bag)
    with open(next(bag.glob('*.mcap')), 'rb') as stream:
        decoded = sum(1 for _ in make_reader(
            stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert decoded == sum(data.counts().values()) > 0
    assert f'Complete:     {"yes" if complete else "no"}' in describe(bag)
    time.sleep(0.3)
    assert processes_on_domain(run.domain) == []
    assert zombie_files() == []


@pytest.mark.parametrize('node', sorted(MODULES))
def test_kill_9_of_any_node_is_reported_within_2_s_with_a_readable_bag(tmp_path, node):
    bag = tmp_path / 'bag'
    # the fault and state estimators run where a scenario names one
    run = Run({'': 'paper_fig4_dsf', 'estimator': 'hover_fault_ekf',
               'state_estimator': 'hover_fault_suite'}[graph.node(node).runs_with],
              '--bag', str(bag))
    wait_for_bytes(run.proc, bag, 1_000_000, run.text)      # a tenth of the run is on the disk
    killed_at = time.monotonic()
    os.kill(run.pid_of(MODULES[node]), signal.SIGKILL)
    assert run.wait() == 1, run.text()
    noticed = run.when(f'node {node} was killed by SIGKILL')
    assert noticed is not None and noticed - killed_at < 2.0, run.text()
    if node == 'recorder':
        assert f'node recorder did not close the bag {bag}: recovered' in run.text(), run.text()
    assert_clean(run, bag, complete=False)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_sigint_and_sigterm_to_the_entry_script_close_the_bag(tmp_path, signum):
    bag = tmp_path / 'bag'
    run = Run('paper_fig4_dsf', '--bag', str(bag))
    wait_for_bytes(run.proc, bag, 1_000_000, run.text)      # a tenth of the run is on the disk
    run.proc.send_signal(signum)
    assert run.wait() == 130, run.text()
    assert_clean(run, bag, complete=False)
    counts = read_bag(bag).recorded_counts()
    assert all(c['received'] == c['written'] for c in counts.values())


ROGUE = '''
import math, sys, time
import rclpy
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from quad_ftc_ros.ros.qos import CONTRACT_QOS
rclpy.init()
node = rclpy.create_node('rogue')
thrust = node.create_publisher(JointState, '/quad/thrust_applied', CONTRACT_QOS)
odom = node.create_publisher(Odometry, '/quad/odom_delayed', CONTRACT_QOS)
deadline = time.monotonic() + 20
while (thrust.get_subscription_count() < 2 or odom.get_subscription_count() < 2) \\
        and time.monotonic() < deadline:
    time.sleep(0.05)
for _ in range(20):
    bad = JointState(name=['rotor_1', 'rotor_2', 'rotor_3', 'rotor_4'],
                     effort=[math.nan, 1.0, 1.0, math.inf])
    thrust.publish(bad)
    short = JointState(effort=[1.0, 2.0])
    thrust.publish(short)
    nan_odom = Odometry()
    nan_odom.pose.pose.orientation.w = 1.0
    nan_odom.pose.pose.position.x = math.nan
    odom.publish(nan_odom)
    time.sleep(0.05)
for pub in (thrust, odom):
    pub.wait_for_all_acked()
print('rogue done', flush=True)
'''


def test_nan_and_malformed_messages_are_rejected_and_never_integrated(tmp_path):
    bag = tmp_path / 'bag'
    run = Run('paper_fig4_dsf', '--bag', str(bag))
    env = {**os.environ, 'ROS_DOMAIN_ID': str(run.domain)}
    rogue = subprocess.run([sys.executable, '-c', ROGUE], env=env, capture_output=True,
                           text=True, timeout=90)
    assert 'rogue done' in rogue.stdout, rogue.stderr
    status = run.wait()
    # The rogue messages are on the graph's topics, so the bag holds more than one per step:
    # the run says so and fails rather than passing a bag that is not what the loop did.
    assert status == 1, run.text()
    assert re.search(r'expected 4000 messages per topic, got .*/quad/thrust_applied 40[1-4]\d',
                     run.text()), run.text()
    logs = {name: (bag / 'run' / f'{name}.log').read_text()
            for name in ('plant', 'smc_controller')}
    assert '/quad/thrust_applied rejected: effort is not finite' in logs['plant']
    assert '40 commands rejected, 0 clipped' in logs['plant']     # NaN/inf and short ones
    assert ('/quad/odom_delayed rejected: pose.pose.position is not finite'
            in logs['smc_controller'])
    data = read_bag(bag)
    expected = simulate(load_scenario('paper_fig4_dsf'))
    np.testing.assert_allclose(data['/quad/odom'].values['state'], expected.state, atol=1e-9)
    assert np.all(np.isfinite(data['/quad/thrust_cmd'].values['effort']))
    assert_clean(run, bag, complete=True)


def test_a_stalled_node_trips_the_watchdog_naming_the_topic(tmp_path):
    bag = tmp_path / 'bag'
    run = Run('paper_fig4_dsf', '--bag', str(bag), '--step-timeout', '1.0')
    wait_for_bytes(run.proc, bag, 1_000_000, run.text)
    os.kill(run.pid_of(MODULES['smc_controller']), signal.SIGSTOP)
    assert run.wait() == 1, run.text()
    assert re.search(r'node plant exited \(status 1\): .*watchdog: no /quad/thrust_applied '
                     r'stamped [\d.]+ s within 1 s', run.text()), run.text()
    assert_clean(run, bag, complete=False)


# A node that reports, from a callback while spinning, how many objects the collector skips.
FROZEN = '''
import gc, sys
from quad_ftc_ros.ros.nodes import main
from quad_ftc_ros.ros.nodes.base import QuadNode
class Counts(QuadNode):
    def __init__(self):
        super().__init__('counts')
        self.create_timer(0.05, self.report)
    def report(self):
        print(f'frozen {gc.get_freeze_count()}', flush=True)
        self.finish(0, 'done')
sys.exit(main.run_node(Counts))
'''


def test_a_spinning_node_keeps_its_startup_objects_out_of_the_collector():
    # A full collection over the ~80,000 objects a node starts with took 55 ms of processor
    # time under load: in a window of 20 wall-clock steps, enough to read as a plug-in that
    # cannot keep up (StepPace)
    node = subprocess.run([sys.executable, '-c', FROZEN], capture_output=True, text=True,
                          timeout=60, cwd=REPO)
    assert node.returncode == 0, node.stderr
    frozen = int(re.search(r'frozen (\d+)', node.stdout).group(1))
    assert frozen > 10_000, node.stdout


# A node that finishes, then stalls in the middleware's teardown (as a busy machine once did).
STALLED_TEARDOWN = '''
import sys, time
from quad_ftc_ros.ros.nodes import main
from quad_ftc_ros.ros.nodes.base import QuadNode
main.TEARDOWN_LIMIT = 1.0
class Stalls(QuadNode):
    def __init__(self):
        super().__init__('stalls')
        self.create_timer(0.1, lambda: self.finish({status}, 'done'))
    def destroy_node(self):
        time.sleep(120)
sys.exit(main.run_node(Stalls))
'''


@pytest.mark.parametrize('status', [0, 1])
def test_a_node_stalled_in_teardown_exits_with_its_status_naming_the_stage(status):
    node = subprocess.run([sys.executable, '-c', STALLED_TEARDOWN.format(status=status)],
                          capture_output=True, text=True, timeout=60, cwd=REPO)
    assert node.returncode == status, node.stderr
    assert (f'[stalls] teardown stalled 1 s (in destroy_node): exiting with status {status} '
            'without it') in node.stderr, node.stderr


def test_soak_twenty_runs_lose_nothing_and_leave_nothing(tmp_path):
    scenario = tmp_path / 'short.yaml'
    scenario.write_text(SHORT.format(duration=1.0))
    domains, seen, left = [], [], set()
    for pair in range(10):                 # two at a time: twenty runs, less wall time
        bags = [tmp_path / f'bag{2 * pair + i}' for i in range(2)]
        runs = [Run(str(scenario), '--bag', str(bag)) for bag in bags]
        watch = ShmWatch([run.proc.pid for run in runs])
        domains += [run.domain for run in runs]
        for run in runs:
            assert run.wait() == 0, run.text()
        left |= watch.leftovers()
        seen.append(bool(watch.seen))
        for bag in bags:
            data = read_bag(bag)
            assert all(len(data[t]) == 200 for t in PER_STEP_TOPICS), data.counts()
            recorded = data.recorded_counts()
            assert all(recorded[t] == {'received': 200, 'written': 200}
                       for t in PER_STEP_TOPICS)
    time.sleep(0.5)
    assert all(processes_on_domain(d) == [] for d in set(domains))
    assert all(seen)                                         # each watch saw its run
    assert left == set()                                     # no shared-memory leftovers


def test_info_and_recover_on_a_bag_whose_recorder_was_killed(tmp_path, start_node):
    bag = tmp_path / 'cut'
    recorder = start_node(MODULES['recorder'], {'bag_path': str(bag),
                                                'topics': ['/quad/odom'],
                                                'types': ['nav_msgs/msg/Odometry']})
    publisher = subprocess.Popen([sys.executable, '-c', '''
import time, rclpy
from nav_msgs.msg import Odometry
from quad_ftc_ros.ros.qos import CONTRACT_QOS
rclpy.init(); node = rclpy.create_node('feeder')
pub = node.create_publisher(Odometry, '/quad/odom', CONTRACT_QOS)
while pub.get_subscription_count() == 0: time.sleep(0.02)
for k in range(300):
    msg = Odometry(); msg.header.stamp.nanosec = k * 5_000_000; msg.pose.pose.orientation.w = 1.0
    pub.publish(msg); time.sleep(0.005)
pub.wait_for_all_acked(); print('fed', flush=True)
'''], stdout=subprocess.PIPE, text=True)
    assert 'fed' in publisher.communicate(timeout=60)[0]
    time.sleep(1.0)                            # past the next chunk flush
    os.kill(recorder.proc.pid, signal.SIGKILL)
    recorder.proc.wait()
    info = subprocess.run(CLI + ['info', str(bag)], capture_output=True, text=True, timeout=60)
    assert info.returncode == 1 and 'quad-ftc recover' in info.stdout
    done = subprocess.run(CLI + ['recover', str(bag)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert len(read_bag(bag)['/quad/odom']) == 300         # everything up to the last flush
    assert 'Complete:     no' in describe(bag)


def test_the_files_a_node_killed_in_a_test_leaves_are_removed_when_the_test_ends(tmp_path,
                                                                               start_node,
                                                                               ros):
    probe = ros.create_node('shm_probe')
    try:
        with own_shm_removed():
            recorder = start_node(MODULES['recorder'], {'bag_path': str(tmp_path / 'bag'),
                                                        'topics': ['/quad/odom'],
                                                        'types': ['nav_msgs/msg/Odometry']})
            watch = ShmWatch([recorder.proc.pid])
            deadline = time.monotonic() + 60
            # its participant is discovered, its segments mapped and seen
            while not (watch.seen and probe.count_subscribers('/quad/odom') >= 1):
                assert time.monotonic() < deadline and recorder.proc.poll() is None, \
                    recorder.output()
                time.sleep(0.05)
            os.kill(recorder.proc.pid, signal.SIGKILL)
            recorder.proc.wait()
            left = watch.leftovers()
            assert left, watch.seen                # the kill left files behind
        assert [name for name in left if (Path('/dev/shm') / name).exists()] == []
    finally:
        probe.destroy_node()


# --- the bag folder, before any node starts ------------------------------------------------

@pytest.fixture
def small_tmpfs(tmp_path):
    """A 512 KiB tmpfs (and a read-only one) mounted for the test; skipped where mounting is
    not allowed."""
    mounted = []

    def mount(name: str, *options: str) -> Path:
        point = tmp_path / name
        point.mkdir()
        done = subprocess.run(['mount', '-t', 'tmpfs', '-o', ','.join(options), 'tmpfs',
                               str(point)], capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f'cannot mount a tmpfs here: {done.stderr.strip()}')
        mounted.append(point)
        return point

    yield mount
    for point in mounted:
        subprocess.run(['umount', str(point)], check=False)


@pytest.mark.parametrize('case', ['parent is a file', 'under /proc', 'read-only', 'too small'])
def test_a_bag_folder_that_cannot_hold_the_run_is_refused_before_any_node(
        tmp_path, small_tmpfs, case):
    scenario = tmp_path / 'scenario.yaml'
    scenario.write_text(GOOD.replace('duration: 1.0', 'duration: 2.0'))
    if case == 'parent is a file':
        (tmp_path / 'a_file').write_text('x')
        bag, expected = tmp_path / 'a_file' / 'bag', f'{tmp_path / "a_file"} is a file'
    elif case == 'under /proc':
        bag, expected = Path('/proc/quad_ftc_bag'), 'cannot write in /proc'
    elif case == 'read-only':
        folder = small_tmpfs('ro', 'ro', 'size=64k')
        bag, expected = folder / 'bag', f'cannot write in {folder} (Read-only file system)'
    else:
        folder = small_tmpfs('small', 'size=512k')
        bag, expected = folder / 'bag', 'has 0.52 MB free, the run records about 0.96 MB'
    done = subprocess.run(CLI + ['run', str(scenario), '--bag', str(bag)], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], done.stderr
    assert 'ROS_DOMAIN_ID' not in done.stdout and not bag.exists()
    if case == 'too small':       # a quarter of it fits: the same run compressed goes ahead
        zstd = subprocess.run(CLI + ['run', str(scenario), '--bag', str(bag),
                                     '--compression', 'zstd'],
                              capture_output=True, text=True, timeout=120)
        assert zstd.returncode == 0, zstd.stdout + zstd.stderr


# --- parallel runs ---------------------------------------------------------------------------

PARALLEL_CAMPAIGN = '''\
name: alongside
base: {base}
grid:
  faults.0.k: [1.0, 0.8, 0.7]
  faults.0.rotor: [1, 2]
'''


def test_four_runs_and_a_campaign_at_once_give_the_bags_of_single_runs(tmp_path):
    import pyarrow.parquet as pq

    from quad_ftc_ros.bags.diff import diff_recordings, first_divergence
    from quad_ftc_ros.campaigns.engine import results_dir

    scenarios = []
    for i in range(4):        # four different runs: other references, faults and delays
        path = tmp_path / f'run{i}.yaml'
        path.write_text(SHORT.format(duration=2.0).replace('x: 1.0', f'x: {1.0 + i}')
                        .replace('rotor: 1', f'rotor: {i + 1}'))
        scenarios.append(path)
    alone = []
    for i, path in enumerate(scenarios):
        bag = tmp_path / f'alone{i}'
        run = Run(str(path), '--bag', str(bag))
        assert run.wait() == 0, run.text()
        alone.append(read_bag(bag))
    campaign = tmp_path / 'alongside.yaml'
    campaign.write_text(PARALLEL_CAMPAIGN.format(base=scenarios[0]))
    sweep = subprocess.Popen(CLI + ['campaign', str(campaign), '--out', str(tmp_path / 'c'),
                                    '--workers', '1'], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    runs = [Run(str(path), '--bag', str(tmp_path / f'together{i}'))
            for i, path in enumerate(scenarios)]
    shm = ShmWatch([run.proc.pid for run in runs])
    for i, run in enumerate(runs):
        assert run.wait(timeout=300) == 0, run.text()
        together = read_bag(tmp_path / f'together{i}')
        reports = diff_recordings(alone[i].topics, together.topics, PER_STEP_TOPICS, 0.0)
        assert first_divergence(reports) is None, (i, first_divergence(reports))
        assert max(r.max_abs_diff for r in reports) == 0.0
    # no domain collision: runs that were alive at once had their own (on a starved machine a
    # run can end before the next has started; its domain is then free again)
    for a, b in itertools.combinations(runs, 2):
        if a.domain == b.domain:
            began = [run.when('ROS_DOMAIN_ID=') for run in (a, b)]
            ended = [run.lines[-1][0] for run in (a, b)]      # its summary: after the release
            assert ended[0] < began[1] or ended[1] < began[0], (a.domain, began, ended)
    output, _ = sweep.communicate(timeout=300)
    assert sweep.returncode == 0, output
    assert len(pq.read_table(results_dir(tmp_path / 'c')).column('run_id')) == 6
    time.sleep(0.5)
    assert all(processes_on_domain(run.domain) == [] for run in runs)
    assert shm.seen                                             # the watch saw the runs
    assert shm.leftovers() == set()                             # no shared-memory leftovers


# --- a disk that fills up during the run -----------------------------------------------------

def fill(folder: Path, leave: int = 64 * 1024) -> Path:
    """Fill the file system of ``folder`` up to ``leave`` bytes free."""
    filler = folder / 'filler'
    with open(filler, 'wb') as stream:
        block = b'\0' * (1 << 20)
        while shutil.disk_usage(folder).free > leave + len(block):
            stream.write(block)
            stream.flush()
        rest = shutil.disk_usage(folder).free - leave
        if rest > 0:
            stream.write(b'\0' * rest)
    return filler


def test_a_disk_that_fills_during_the_run_stops_it_cleanly_and_keeps_what_was_flushed(
        tmp_path, small_tmpfs):
    folder = small_tmpfs('disk', 'size=48m')
    scenario = tmp_path / 'long.yaml'
    scenario.write_text(SHORT.format(duration=60.0))
    bag = folder / 'bag'
    run = Run(str(scenario), '--bag', str(bag))
    # The loop runs and chunks are on the disk.
    flushed = wait_for_bytes(run.proc, bag, 1_000_000, run.text)
    fill(folder)
    status = run.wait(timeout=120)
    text = run.text()
    assert status == 1, text
    assert 'Traceback' not in text
    assert_named(run)
    errors = [line for _, line in run.lines if 'disk full' in line or 'not recovered' in line
              or 'run logs kept' in line]
    headline = next(line for line in run.errors if line.startswith('quad-ftc run: node recorder'))
    assert f'disk full in {folder}' in headline and 'MB of the bag on it' in headline, text
    on_disk = int(re.search(r'\((\d+) messages in the chunks flushed\)', headline).group(1))
    stderr_lines = [line for line in text.splitlines() if line.strip()]
    assert len(stderr_lines) <= 20, text
    # recovery needs room it does not have: it says so and leaves the partial file
    assert any('bag not recovered' in line and f'quad-ftc recover {bag}' in line
               for line in errors), text
    mcap = bag / 'bag.mcap'
    assert mcap.is_file() and mcap.stat().st_size >= flushed
    kept = next(line for line in errors if 'run logs kept in' in line)
    assert 'No space left on device)' in kept and 'Errno' not in kept, kept
    run_dir = Path(kept.split('run logs kept in ')[1].split(' ')[0])
    assert (run_dir / 'recorder.log').is_file()
    # with room again, `quad-ftc recover` rebuilds it from the chunks that were flushed
    (folder / 'filler').unlink()
    recovered = subprocess.run(CLI + ['recover', str(bag)], capture_output=True, text=True,
                               timeout=60)
    assert recovered.returncode == 0, recovered.stdout + recovered.stderr
    data = read_bag(bag)
    assert 200 < len(data['/quad/odom']) < 12000
    assert sum(data.counts().values()) >= on_disk > 0     # what the line said is all there
    assert 'Complete:     no' in describe(bag)
    assert processes_on_domain(run.domain) == []
    shutil.rmtree(run_dir, ignore_errors=True)


# --- strangers on a shared domain ------------------------------------------------------------

def test_strangers_on_a_chosen_domain_are_refused_before_the_run_or_warned_without_a_plant(
        tmp_path, ros):
    from sensor_msgs.msg import JointState

    domain = int(os.environ['ROS_DOMAIN_ID'])       # this test process's private domain
    intruder = ros.create_node('intruder')
    intruder.create_publisher(JointState, '/quad/thrust_applied', 10)
    namesake = ros.create_node('plant')
    scenario = tmp_path / 'short.yaml'
    scenario.write_text(SHORT.format(duration=1.0))
    try:
        done = subprocess.run(CLI + ['run', str(scenario), '--domain', str(domain), '--bag',
                                     str(tmp_path / 'bag')], capture_output=True, text=True,
                              timeout=60)
        assert done.returncode == 2, done.stdout + done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1, done.stderr
        assert (f'--domain {domain}: a node named /plant is already on domain {domain} '
                '(and 1 more)') in lines[0]
        assert not (tmp_path / 'bag').exists() and 'ROS_DOMAIN_ID' not in done.stdout
        namesake.destroy_node()
        namesake = None
        done = subprocess.run(CLI + ['run', str(scenario), '--domain', str(domain), '--bag',
                                     str(tmp_path / 'bag')], capture_output=True, text=True,
                              timeout=60)
        assert done.returncode == 2
        assert (f'/quad/thrust_applied already has a publisher on domain {domain}: node '
                '/intruder') in done.stderr
        # without a plant (a real vehicle's run) the same is a warning, and the run goes on
        source = Run(str(scenario), '--realtime', '--no-plant', '--domain', str(domain),
                     '--bag', str(tmp_path / 'live'))
        deadline = time.monotonic() + 30
        while source.when('waiting for') is None:
            assert time.monotonic() < deadline and source.proc.poll() is None, source.text()
            time.sleep(0.1)
        assert source.when(f'warning: --domain {domain}: /quad/thrust_applied already has a '
                           'publisher') is not None, source.text()
    finally:
        intruder.destroy_node()
        if namesake is not None:
            namesake.destroy_node()


# --- a long run ------------------------------------------------------------------------------

def test_five_simulated_minutes_keep_every_process_memory_flat(tmp_path):
    import psutil

    from quad_ftc_ros.bags.reader import message_counts

    scenario = tmp_path / 'five_minutes.yaml'
    scenario.write_text(SHORT.format(duration=300.0))
    bag = tmp_path / 'bag'
    run = Run(str(scenario), '--bag', str(bag), '--composed', '--compression', 'zstd',
              '--markers-every', '0')
    entry = psutil.Process(run.proc.pid)
    # (bytes of the bag written so far, the processes' RSS [MiB]): progress is what the
    # recorder has written, not the wall clock (a starved machine runs the loop slower).
    samples: list[tuple[int, dict[int, float]]] = []
    # While the loop runs: once the bag is closed the entry script reads it for the summary.
    while run.proc.poll() is None and not (bag / 'metadata.yaml').exists():
        rss = {}
        for member in [entry, *entry.children(recursive=True)]:
            try:
                rss[member.pid] = member.memory_info().rss / 2**20
            except psutil.Error:
                continue
        written = sum(path.stat().st_size for path in bag.glob('*.mcap')) if bag.is_dir() else 0
        samples.append((written, rss))
        time.sleep(0.5)
    assert run.wait() == 0, run.text()
    # after the first 30 simulated seconds (a tenth of the bag), no process grows by 10 MB
    # (a leak of 40 kB per simulated second would; an hour is benchmarks/bench_long.py's)
    final = max(written for written, _ in samples)
    baseline = next(s for s in samples if s[0] >= final / 10)
    for pid, start_rss in baseline[1].items():
        later = [s[1][pid] for s in samples if s[0] >= baseline[0] and pid in s[1]]
        assert max(later) - start_rss < 10.0, (pid, start_rss, max(later))
    assert len(baseline[1]) >= 2                # the entry script and the composed process
    counts = message_counts(bag)
    assert all(counts[t] == 60_000 for t in PER_STEP_TOPICS), counts


# --- logs and the user's home ------------------------------------------------------------------

def test_runs_sims_plots_and_campaigns_write_nothing_to_the_home_folder(tmp_path):
    home = tmp_path / 'home'
    home.mkdir()
    env = {key: value for key, value in os.environ.items()
           if not key.startswith(('XDG_', 'MPLCONFIGDIR', 'ROS_LOG_DIR'))}
    env['HOME'] = str(home)
    scenario = tmp_path / 'short.yaml'
    scenario.write_text(SHORT.format(duration=1.0))
    campaign = tmp_path / 'tiny.yaml'
    campaign.write_text(f'name: tiny\nbase: {scenario}\ngrid: {{faults.0.k: [1.0, 0.8]}}\n')
    bag = tmp_path / 'bag'
    for command in (['run', str(scenario), '--bag', str(bag)],
                    ['sim', str(scenario), '--out', str(tmp_path / 'run.npz')],
                    ['plot', str(bag), '--out', str(tmp_path / 'figures')],
                    ['campaign', str(campaign), '--out', str(tmp_path / 'c'), '--workers', '1',
                     '--plot']):
        done = subprocess.run(CLI + command, capture_output=True, text=True, timeout=180,
                              env=env, cwd=tmp_path)
        assert done.returncode == 0, (command, done.stdout + done.stderr)
    assert sorted(p.relative_to(home).as_posix() for p in home.rglob('*')) == []
    assert list((bag / 'run' / 'ros_log').iterdir())          # the ROS logs are in the bag
