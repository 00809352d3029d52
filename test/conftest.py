"""Shared fixtures: every ROS process a test starts is on loopback, on a private domain."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any, Callable

import pytest

from quad_ftc_ros.ros.run.domains import DomainLease, processes_on_domain  # noqa: F401
from quad_ftc_ros.ros.run.params_files import write_params_file  # noqa: F401

# Set before anything creates a DDS participant: this process and every child stay private.
_LEASE = DomainLease()
os.environ['ROS_DOMAIN_ID'] = str(_LEASE.domain)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)
os.environ.setdefault('ROS_LOG_DIR',
                      str(Path(os.environ.get('TMPDIR', '/tmp')) / 'quad_ftc_test_log'))
os.environ['PYTHONUNBUFFERED'] = '1'

REPO = Path(__file__).resolve().parents[1]
# Every test of these folders starts real processes: DDS participants, nodes, graphs.
SLOW_FOLDERS = ('integration', 'regression')
# A vehicle the project does not ship: heavier than the OS4, shorter arms, its own thrust
# limit, and an H rather than a square X (0.12 m forward, 0.2 m sideways), so that no symmetry
# hides a wrong axis. Tests write it to a file of their own.
H_FRAME = {
    'name': 'test_h', 'mass': 0.9, 'inertia': [0.008, 0.012, 0.018],
    'rotors': [{'position': [0.12, -0.2, 0.01], 'spin': 'ccw'},
               {'position': [-0.12, 0.2, 0.01], 'spin': 'ccw'},
               {'position': [0.12, 0.2, 0.01], 'spin': 'cw'},
               {'position': [-0.12, -0.2, 0.01], 'spin': 'cw'}],
    'torque_ratio': 0.02, 'thrust': {'command': 'newtons', 'max': 4.0},
}


def pytest_sessionstart(session):
    """The inertial EKF's kernels compiled (or loaded from their cache) once, before any test:
    in a fresh checkout the first compilation takes seconds, which a node process would
    otherwise spend inside a graph test's start-up."""
    from quad_ftc_ros.core.state_estimators import kernels

    kernels.warm(batch=False)
    kernels.warm(batch=True)


def pytest_collection_modifyitems(items):
    """The quick tier (-m "not slow") is test/unit without the tests marked slow there."""
    for item in items:
        if Path(item.path).relative_to(REPO / 'test').parts[0] in SLOW_FOLDERS:
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope='module', autouse=True)
def no_idle_cluster():
    """A module that ran sweeps leaves no Dask LocalCluster idling into the next one (its
    worker processes would share the cores with the wall-clock tests)."""
    yield
    from quad_ftc_ros.evaluation.executor import close_local_clusters

    close_local_clusters()


@contextlib.contextmanager
def own_shm_removed():
    """Remove, on leaving, the Fast DDS files in /dev/shm made or touched inside the block
    that no live process uses: what a process killed with SIGKILL there (a node, a recorder,
    a campaign's workers) left behind. The files of processes that were not the block's are
    left alone."""
    from quad_ftc_ros.ros.run.shm import fastdds_files, zombie_files

    before, started = fastdds_files(), time.time()
    yield
    for path in zombie_files(min_age=0.0) if fastdds_files() else []:
        try:
            if path.name not in before or path.stat().st_mtime >= started:
                path.unlink()
        except FileNotFoundError:
            continue


@pytest.fixture(autouse=True)
def no_shm_left_by_kills():
    """A later run's start-up sweep finds nothing a test's kills left, so it has nothing to
    report. The tests of quad-ftc's own cleanup look for leftovers before this runs."""
    with own_shm_removed():
        yield


@pytest.fixture(scope='session')
def ros():
    """rclpy initialised once for the test process (on the private domain)."""
    import rclpy

    rclpy.init()
    yield rclpy
    rclpy.try_shutdown()


class NodeProcess:
    """A node started as its own process, as ``python -m <module> --ros-args ...``."""

    def __init__(self, module: str, tmp_path: Path, params: dict[str, Any] | None = None,
                 ros_args: list[str] | None = None, name: str | None = None) -> None:
        name = name or module.rsplit('.', 1)[-1]
        args = [sys.executable, '-m', module, '--ros-args']
        if params:
            params_file = tmp_path / f'{name}.params.yaml'
            write_params_file(params_file, {name: {'ros__parameters': params}})
            args += ['--params-file', str(params_file)]
        args += ros_args or []
        self.log = tmp_path / f'{name}.log'
        self._log_handle = open(self.log, 'w')
        self.proc = subprocess.Popen(args, stdout=self._log_handle, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True)

    def output(self) -> str:
        """Everything the node logged so far."""
        return self.log.read_text(errors='replace')

    def stop(self, timeout: float = 10.0) -> int:
        """SIGINT, wait, SIGKILL if needed; return the exit status."""
        stop_process(self.proc, timeout)
        self._log_handle.close()
        return self.proc.returncode


def stop_process(proc: subprocess.Popen, timeout: float = 30.0) -> None:
    """Interrupt a process as Ctrl-C would (so it stops what it started); kill it if it hangs."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


@pytest.fixture
def start_node(tmp_path):
    """Factory of NodeProcess; every node started is stopped at the end of the test."""
    started: list[NodeProcess] = []

    def start(module: str, params: dict[str, Any] | None = None, **kwargs) -> NodeProcess:
        node = NodeProcess(module, tmp_path, params, **kwargs)
        started.append(node)
        return node

    yield start
    for node in started:
        node.stop()


def spin_until(executor, predicate: Callable[[], bool], timeout: float) -> bool:
    """Spin ``executor`` until ``predicate`` holds or ``timeout`` seconds pass."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.02)
    return True


def parameter_client(node, executor, target: str, timeout: float = 30.0):
    """An AsyncParameterClient of ``target`` that has been answered once. Its services being
    matched is not enough: Fast DDS drops a response whose writer has not yet discovered the
    client's response reader (ros2/ros2#1253), which takes longer on a loaded machine; so ask
    ``list_parameters`` (harmless) again until one answer comes, then every later one does."""
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(node, target)
    deadline = time.monotonic() + timeout
    assert client.wait_for_services(timeout_sec=timeout), f'{target} has no parameter services'
    while not spin_until(executor, client.list_parameters([], 1).done, 1.0):
        assert time.monotonic() < deadline, f'{target} never answered a parameter request'
    return client


def wait_for_bytes(proc: subprocess.Popen, bag: Path, size: int,
                   output: Callable[[], str]) -> int:
    """Until the bag's MCAP file holds ``size`` bytes (a slow machine may take seconds to start
    the loop after the recorder created the file); the size then. ``output``: the run's text,
    for the failure message if it ended first."""
    deadline = time.monotonic() + 60
    while (written := sum(path.stat().st_size for path in bag.glob('*.mcap'))) < size:
        assert time.monotonic() < deadline, f'the bag never reached {size} bytes'
        assert proc.poll() is None, output()
        time.sleep(0.05)
    return written


class ShmWatch:
    """The Fast DDS files in /dev/shm that the processes descending from ``roots`` map or hold
    open, sampled every 20 ms while they run: what a check for leftovers may count (files of
    other ROS processes on the machine are not a test's)."""

    def __init__(self, roots: list[int]) -> None:
        import threading

        self.roots = set(roots)
        self.seen: set[str] = set()
        self.done = threading.Event()
        self.thread = threading.Thread(target=self._sample, daemon=True)
        self.thread.start()

    def _descendants(self) -> set[int]:
        parent = {}
        for proc in Path('/proc').iterdir():
            if proc.name.isdigit():
                try:
                    parent[int(proc.name)] = int((proc / 'stat').read_text().rsplit(')', 1)[1]
                                                 .split()[1])
                except (OSError, IndexError, ValueError):
                    continue
        ours = set(self.roots)
        grew = True
        while grew:
            new = {pid for pid, ppid in parent.items() if ppid in ours} - ours
            ours |= new
            grew = bool(new)
        return ours

    def _sample(self) -> None:
        while not self.done.wait(0.02):
            for pid in self._descendants():
                proc = Path('/proc') / str(pid)
                try:
                    paths = [line.split(maxsplit=5)[-1] for line in
                             (proc / 'maps').read_text().splitlines() if '/dev/shm/' in line]
                    paths += [os.readlink(fd) for fd in (proc / 'fd').iterdir()]
                except OSError:
                    continue
                self.seen |= {Path(path.removesuffix(' (deleted)')).name for path in paths
                              if path.startswith('/dev/shm/') and 'fastrtps_' in path}

    def leftovers(self) -> set[str]:
        """The files seen that still exist and belong to nobody (call once the processes have
        exited), judged as ``quad-ftc`` cleans them (ros.run.shm.zombie_files): a port segment
        that another ROS graph on the machine shares with ours is that graph's, and so is the
        port's semaphore while its segment is in use (it is opened only for a moment at a
        time, so no process holds it between)."""
        from quad_ftc_ros.ros.run.shm import zombie_files

        self.done.set()
        self.thread.join()
        left = {name for name in self.seen if (Path('/dev/shm') / name).exists()}
        return left & {path.name for path in zombie_files(min_age=0.0)} if left else left


def strip_topics(source: Path, target: Path, drop: list[str]) -> None:
    """A copy of the bag at ``source`` without the topics ``drop`` (every other connection
    with its definition, QoS and messages, and the custom metadata)."""
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer

    with Reader(source) as reader:
        writer = Writer(target, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        connections = {}
        for connection in reader.connections:
            if connection.topic in drop:
                continue
            connections[connection.id] = writer.add_connection(
                connection.topic, connection.msgtype, msgdef=connection.msgdef.data,
                rihs01=connection.digest, offered_qos_profiles=connection.ext.offered_qos_profiles)
        for connection, timestamp, data in reader.messages():
            if connection.id in connections:
                writer.write(connections[connection.id], timestamp, data)
        from quad_ftc_ros.bags.reader import bag_metadata

        for key, value in (bag_metadata(source).get('custom_data') or {}).items():
            writer.set_custom_data(key, value)
        writer.close()


class Lines:
    """The lines of a child's text stream as they come, read by a thread of their own (so
    that the child never blocks on a full pipe)."""

    def __init__(self, stream) -> None:
        import queue
        import threading

        self.queue: queue.Queue = queue.Queue()
        self.said: list[str] = []
        threading.Thread(target=self._read, args=(stream,), daemon=True).start()

    def _read(self, stream) -> None:
        for line in iter(stream.readline, ''):
            self.queue.put(line)
        self.queue.put(None)

    def until(self, wanted: str, *, timeout: float) -> None:
        """Read up to the first line that holds ``wanted`` (an AssertionError with what came
        when it does not within ``timeout`` seconds, or the stream ends first)."""
        import queue

        deadline = time.monotonic() + timeout
        while True:
            try:
                line = self.queue.get(timeout=max(deadline - time.monotonic(), 0.0))
            except queue.Empty:
                raise AssertionError(f'no {wanted!r} within {timeout:g} s: '
                                     + ''.join(self.said)) from None
            if line is None:
                raise AssertionError(f'the output ended before {wanted!r}: ' + ''.join(self.said))
            self.said.append(line)
            if wanted in line:
                return

    def rest(self) -> str:
        """Everything the stream said, once it has ended."""
        while (line := self.queue.get()) is not None:
            self.said.append(line)
        return ''.join(self.said)


def play_golden_into_no_plant(name: str, tmp_path: Path):
    """Run the golden scenario ``name`` (3 s longer: the margin of a wall-clock start) as a
    no-plant graph on a domain of its own, recording to ``tmp_path/bag``, and play the golden
    bag's /quad/odom into it at the recorded rate once the run says its graph is matched
    (ready.READY: a controller still starting would leave the fault estimator without its
    commands) and the delay node and the recorder listen; (the golden bag, the player's
    result, the run's result, the run's bag)."""
    from quad_ftc_ros.ros.run.golden import golden_dir
    from quad_ftc_ros.ros.run.ready import READY

    golden = golden_dir() / name
    source = (REPO / 'msg_configs' / 'scenarios' / f'{name}.yaml').read_text()
    assert 'duration: 20.0' in source
    scenario_file = tmp_path / f'{name}_play.yaml'
    scenario_file.write_text(source.replace('duration: 20.0', 'duration: 23.0'))
    bag = tmp_path / 'bag'
    lease = DomainLease()
    env = {**os.environ, 'ROS_DOMAIN_ID': str(lease.domain)}
    cli = [sys.executable, '-m', 'quad_ftc_ros.cli']
    errors = tmp_path / 'run.stderr'
    with open(errors, 'w') as err_file:
        run = subprocess.Popen(cli + ['run', str(scenario_file), '--realtime', '--no-plant',
                                      '--domain', str(lease.domain), '--bag', str(bag)],
                               stdout=subprocess.PIPE, stderr=err_file, text=True, env=env)
    out = Lines(run.stdout)
    try:
        out.until(READY, timeout=150)           # every node of the run is matched
        play = subprocess.run(cli + ['play', str(golden), '--topics', '/quad/odom', '--rate',
                                     '1', '--wait', '2', '--domain', str(lease.domain)],
                              capture_output=True, text=True, timeout=120, env=env)
        run.wait(timeout=120)
    finally:
        stop_process(run)
        lease.release()
    return golden, play, subprocess.CompletedProcess(run.args, run.returncode, out.rest(),
                                                     errors.read_text()), bag


def joint_state_names(bag: Path) -> dict[str, set[tuple[str, ...]]]:
    """Every JointState topic of a bag that has messages, with the name lists they carry (a
    plot by joint, in Foxglove or PlotJuggler, needs them on every message)."""
    from quad_ftc_ros.bags.reader import bag_messages, decoded_messages

    types, _ = bag_messages(bag, strict=False)
    names = {topic: {tuple(msg.name) for msg in decoded_messages(bag, topic)}
             for topic, msgtype in types.items() if msgtype == 'sensor_msgs/msg/JointState'}
    return {topic: found for topic, found in names.items() if found}


def estimates_as_paired(bag: Path, scenario_file: Path, lag: int):
    """The library estimator over the bag's /quad/odom_delayed, in stamp order, each paired
    with the bag's /quad/thrust_cmd stamped ``lag`` control periods before it (hover thrust
    before the first): the estimates a node that pairs by stamps must have published, whatever
    the arrival times. (stamps, k_hat (N, 4), decisions (N, 4)), or an AssertionError naming
    the first odometry whose command is not in the bag."""
    import numpy as np

    from quad_ftc_ros.bags.reader import read_bag
    from quad_ftc_ros.core.estimators.host import EstimatorHost
    from quad_ftc_ros.core.scenario import load_scenario
    from quad_ftc_ros.core.vehicle import load_model_config

    scenario, vehicle = load_scenario(str(scenario_file)), load_model_config().vehicle
    data = read_bag(bag)
    odometry, commands = data['/quad/odom_delayed'], data['/quad/thrust_cmd']
    command_at = dict(zip(commands.stamp_ns.tolist(), commands.values['effort']))
    host = EstimatorHost(scenario.estimator, vehicle, control_rate=scenario.control_rate,
                         delays=scenario.delays)
    order = np.argsort(odometry.stamp_ns, kind='stable')
    stamps = odometry.stamp_ns[order]
    hover = np.full(4, vehicle.hover_thrust)
    k_hat, decided = [], []
    for stamp, state in zip(stamps.tolist(), odometry.values['state'][order]):
        wanted = stamp - lag * scenario.period_ns
        if wanted < stamps[0]:
            thrusts = hover
        else:
            assert wanted in command_at, f'no command stamped {wanted} ns in {bag}'
            thrusts = command_at[wanted]
        estimate = host.step(stamp, state, thrusts)
        k_hat.append(estimate.k_hat)
        decided.append(estimate.faulty)
    return stamps, np.array(k_hat), np.array(decided, dtype=float)
