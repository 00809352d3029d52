"""``quad-ftc run``: start the graph as separate processes on a private domain and record it."""

from __future__ import annotations

import dataclasses
import datetime
import fcntl
import json
import os
from pathlib import Path
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from typing import Any

import yaml

from quad_ftc_ros.bag.recover import needs_recovery, recover_bag
from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.core.params import CHANNELS, load_model_config, ModelConfig
from quad_ftc_ros.core.scenario import load_scenario, Scenario
from quad_ftc_ros.shm import clean_zombie_segments

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

# node name -> module run as its own process; the recorder starts first, the plant last.
NODES = {
    'recorder': 'quad_ftc_ros.bag.recorder',
    'delay': 'quad_ftc_ros.nodes.delay',
    'fault_injector': 'quad_ftc_ros.nodes.fault_injector',
    'smc_controller': 'quad_ftc_ros.nodes.smc_controller',
    'plant': 'quad_ftc_ros.nodes.plant',
}
# (topic, type) recorded; every one but /quad/reference carries one message per step.
RECORDED = [
    ('/clock', 'rosgraph_msgs/msg/Clock'),
    ('/quad/odom', 'nav_msgs/msg/Odometry'),
    ('/quad/odom_delayed', 'nav_msgs/msg/Odometry'),
    ('/quad/control_effort', 'geometry_msgs/msg/WrenchStamped'),
    ('/quad/thrust_cmd', 'sensor_msgs/msg/JointState'),
    ('/quad/thrust_applied', 'sensor_msgs/msg/JointState'),
    ('/quad/fault_state', 'sensor_msgs/msg/JointState'),
    ('/quad/reference', 'geometry_msgs/msg/PoseStamped'),
]
PER_STEP_TOPICS = [topic for topic, _ in RECORDED if topic != '/quad/reference']


def per_step_topics(realtime: bool) -> list[str]:
    """Topics with one message per step; on the wall clock there is no /clock."""
    return [t for t in PER_STEP_TOPICS if not (realtime and t == '/clock')]
DOMAIN_IDS = range(1, 101)
LOCK_DIR = Path(tempfile.gettempdir()) / 'quad_ftc_ros'
STOP_GRACE = 5.0          # [s] a node has to exit after SIGINT before it is killed
DEFAULT_STEP_TIMEOUT = 5.0   # [s] the lockstep watchdog: longest wait for one step's command
RECORDER_GRACE = 10.0     # [s] the recorder has after the plant finished


class _NoAliasDumper(yaml.SafeDumper):
    """rcl's parameter parser refuses YAML anchors and aliases."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def write_params_file(path: Path, params: dict[str, Any]) -> None:
    """Write a ``--params-file`` that rcl accepts."""
    path.write_text(yaml.dump(params, Dumper=_NoAliasDumper, sort_keys=False))


class Interrupted(Exception):
    """SIGINT or SIGTERM reached the entry script."""


def _as_dict(instance: Any) -> dict[str, Any]:
    return {f.name: getattr(instance, f.name) for f in dataclasses.fields(instance)}


def node_parameters(scenario: Scenario, config: ModelConfig, bag: Path, *,
                    realtime: bool, compression: str = 'none',
                    step_timeout: float = DEFAULT_STEP_TIMEOUT) -> dict[str, dict[str, Any]]:
    """The ``--params-file`` content of every node for a scenario."""
    vehicle = _as_dict(config.vehicle)
    sim_time = {'use_sim_time': not realtime}
    controller = {name: _as_dict(config.controller.channel(name)) for name in CHANNELS}
    controller.update(max_tilt=config.controller.max_tilt, switching=config.controller.switching)
    faults = [dataclasses.asdict(f) for f in scenario.faults]
    metadata = {'scenario': scenario_record(scenario), 'vehicle': vehicle,
                'realtime': realtime}
    params = {
        'plant': {
            'vehicle': vehicle, 'rotor': _as_dict(config.rotor), 'substeps': config.substeps,
            'duration': scenario.duration, 'control_rate': scenario.control_rate,
            'initial_state': [float(v) for v in scenario.initial_state], 'realtime': realtime,
            'min_subscribers': {'odom': 2, 'clock': 1}, 'step_timeout': step_timeout,
        },
        'delay': {**sim_time, 'delay': scenario.delay_table(),
                  'min_subscribers': {'state_delayed': 2}},
        'fault_injector': {**sim_time, 'faults': json.dumps(faults),
                           'min_subscribers': {'thrust_applied': 2, 'fault_state': 1}},
        'smc_controller': {
            **sim_time, 'vehicle': vehicle, 'controller': controller,
            'reference': dataclasses.asdict(scenario.reference),
            'control_rate': scenario.control_rate,
            'min_subscribers': {'effort': 1, 'thrust_cmd': 2},
        },
        'recorder': {
            **sim_time, 'bag_path': str(bag), 'topics': [t for t, _ in RECORDED],
            'types': [m for _, m in RECORDED], 'expected_messages': scenario.steps,
            'expected_topics': per_step_topics(realtime), 'log_time': 'receive' if realtime else 'stamp',
            'metadata_json': json.dumps(metadata), 'compression': compression,
        },
    }
    return {node: {'ros__parameters': values} for node, values in params.items()}


def scenario_record(scenario: Scenario) -> dict[str, Any]:
    """A scenario as plain data, stored in the bag so that the bag describes itself."""
    return {
        'name': scenario.name, 'duration': scenario.duration,
        'control_rate': scenario.control_rate,
        'initial_state': dict(zip(STATE_NAMES, map(float, scenario.initial_state))),
        'reference': dataclasses.asdict(scenario.reference),
        'faults': [dataclasses.asdict(f) for f in scenario.faults],
        'delays': scenario.delay_table(), 'source': scenario.source,
    }


class DomainLease:
    """A ROS_DOMAIN_ID that no other run on this machine holds (a file lock per id)."""

    def __init__(self) -> None:
        LOCK_DIR.mkdir(parents=True, exist_ok=True)
        ids = list(DOMAIN_IDS)
        random.shuffle(ids)
        for domain in ids:
            handle = open(LOCK_DIR / f'domain-{domain}.lock', 'w')
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                continue
            self.domain, self._handle = domain, handle
            return
        raise QuadFtcError(f'all ROS domain ids {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1} '
                           'are held by other runs')

    def release(self) -> None:
        """Give the id back."""
        self._handle.close()


def ros_environment(domain: int, log_dir: Path) -> dict[str, str]:
    """Environment of every process of a run: DDS on loopback, a private domain."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_LOG_DIR=str(log_dir), PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0')
    env.pop('ROS_STATIC_PEERS', None)
    return env


def last_lines(path: Path, count: int = 5) -> list[str]:
    """The last non-empty lines of a log file."""
    try:
        lines = path.read_text(errors='replace').splitlines()
    except OSError:
        return []
    return [line for line in lines if line.strip()][-count:]


class Graph:
    """The processes of one run, supervised."""

    def __init__(self, params_file: Path, run_dir: Path, env: dict[str, str]) -> None:
        self.params_file, self.run_dir, self.env = params_file, run_dir, env
        self.processes: dict[str, subprocess.Popen] = {}

    def log_path(self, name: str) -> Path:
        """Where a node's stdout and stderr go."""
        return self.run_dir / f'{name}.log'

    def start(self) -> None:
        """Start every node as its own process, in its own session (Ctrl-C is ours to pass)."""
        for name, module in NODES.items():
            with open(self.log_path(name), 'w') as log:
                self.processes[name] = subprocess.Popen(
                    [sys.executable, '-m', module, '--ros-args', '--params-file',
                     str(self.params_file)],
                    stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                    env=self.env, start_new_session=True)

    def exited(self) -> dict[str, int]:
        """Nodes that have exited, with their status."""
        return {name: proc.returncode for name, proc in self.processes.items()
                if proc.poll() is not None}

    def stop(self) -> None:
        """SIGINT every node still running, then SIGKILL what outlives the grace."""
        for proc in self.processes.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + STOP_GRACE
        for proc in self.processes.values():
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def default_bag_path(scenario: Scenario) -> Path:
    """bags/<scenario>-<timestamp>/ under the working directory."""
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    return Path('bags') / f'{scenario.name}-{stamp}'


def run_graph(scenario_name: str, *, bag: Path | None = None, realtime: bool = False,
              plot: bool = False, config: ModelConfig | None = None,
              compression: str = 'none', step_timeout: float = DEFAULT_STEP_TIMEOUT) -> int:
    """Run a scenario through the ROS 2 graph; return the exit status (0, 1, 2 or 130)."""
    scenario = load_scenario(scenario_name)
    config = load_model_config() if config is None else config
    if not step_timeout > 0.0:
        raise QuadFtcError(f'--step-timeout {step_timeout}: must be > 0 s')
    bag = default_bag_path(scenario) if bag is None else Path(bag)
    if bag.exists():
        raise QuadFtcError(f'--bag {bag}: already exists; choose a new folder')
    bag.parent.mkdir(parents=True, exist_ok=True)
    run_dir = Path(tempfile.mkdtemp(prefix=f'quad-ftc-{scenario.name}-'))
    params_file = run_dir / 'params.yaml'
    write_params_file(params_file, node_parameters(scenario, config, bag.resolve(),
                                                   realtime=realtime, compression=compression,
                                                   step_timeout=step_timeout))
    lease = DomainLease()
    graph = Graph(params_file, run_dir, ros_environment(lease.domain, run_dir / 'ros_log'))
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def interrupt(signum, frame):
        raise Interrupted()

    for signum in previous:
        signal.signal(signum, interrupt)
    status = EXIT_OK
    wall_start = time.monotonic()
    print(f'{scenario.name}: {scenario.steps} steps at {scenario.control_rate:g} Hz, '
          f'{"real time" if realtime else "lockstep"}, ROS_DOMAIN_ID={lease.domain}', flush=True)
    try:
        graph.start()
        status = _supervise(graph)
    except Interrupted:
        print('interrupted: stopping the graph and closing the bag', file=sys.stderr)
        status = EXIT_INTERRUPTED
    finally:
        try:
            graph.stop()
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            lease.release()
    wall = time.monotonic() - wall_start
    _recover_if_needed(bag)
    removed = clean_zombie_segments()
    if removed:
        print(f'removed {len(removed)} shared-memory files left by killed processes',
              file=sys.stderr)
    _keep_run_files(run_dir, bag)
    if status == EXIT_OK:
        status = _summarize(bag, scenario, config, wall, per_step_topics(realtime))
    elif (bag / 'metadata.yaml').is_file():
        print(f'bag (partial): {bag}')
    if status == EXIT_OK and plot:
        from quad_ftc_ros.analysis.figures import plot_bags

        for path in plot_bags([bag], bag / 'figures'):
            print(f'figure: {path}')
    return status


def _supervise(graph: Graph) -> int:
    """Wait for the plant to finish and the recorder to close; any other exit is a failure."""
    finishers = ('plant', 'recorder')
    first_done_at = None
    while True:
        exited = graph.exited()
        for name, code in exited.items():
            if name in finishers and code == 0:
                continue
            lines = last_lines(graph.log_path(name))
            reason = 'exited' if code >= 0 else f'was killed by signal {-code}'
            print(f'node {name} {reason} (status {code}): '
                  f'{lines[-1] if lines else "no log output"}', file=sys.stderr)
            for line in lines[:-1]:
                print(f'  {name}: {line}', file=sys.stderr)
            return EXIT_FAILED
        done = [name for name in finishers if name in exited]
        if len(done) == len(finishers):
            return EXIT_OK
        if done and first_done_at is None:
            first_done_at = time.monotonic()
        if first_done_at is not None and time.monotonic() - first_done_at > RECORDER_GRACE:
            waiting = next(name for name in finishers if name not in done)
            print(f'{waiting} did not finish within {RECORDER_GRACE:g} s of '
                  f'{done[0]}', file=sys.stderr)
            return EXIT_FAILED
        time.sleep(0.02)


def _recover_if_needed(bag: Path) -> None:
    """Rebuild the bag of a recorder that died before closing it."""
    if needs_recovery(bag):
        try:
            counts = recover_bag(bag)
        except QuadFtcError as exc:
            print(f'bag could not be recovered: {exc}', file=sys.stderr)
            return
        print(f'recorder did not close the bag: recovered {sum(counts.values())} messages '
              'written before it died (marked incomplete)', file=sys.stderr)


def _keep_run_files(run_dir: Path, bag: Path) -> None:
    """Move the parameters and logs of the run into the bag folder, beside the .mcap."""
    if bag.is_dir():
        target = bag / 'run'
        shutil.copytree(run_dir, target, dirs_exist_ok=True)
    shutil.rmtree(run_dir, ignore_errors=True)


def _summarize(bag: Path, scenario: Scenario, config: ModelConfig, wall: float,
               topics: list[str]) -> int:
    """Check the bag holds one message per topic per step, then print the metrics from it."""
    from quad_ftc_ros.analysis.metrics import bag_metrics
    from quad_ftc_ros.bag.reader import read_bag
    from quad_ftc_ros.cli import print_metrics

    data = read_bag(bag)
    counts = data.counts()
    recorded = data.recorded_counts() or {}
    wrong = {t: counts.get(t, 0) for t in topics if counts.get(t, 0) != scenario.steps}
    if wrong:
        print(f'bag {bag}: expected {scenario.steps} messages per topic, got '
              + ', '.join(f'{t} {n}' for t, n in wrong.items()), file=sys.stderr)
        return EXIT_FAILED
    lost = {t: c for t, c in recorded.items() if t in topics
            and not c['received'] == c['written'] == scenario.steps}
    if lost or not recorded:
        print(f'bag {bag}: the recorder received/wrote '
              + (', '.join(f'{t} {c["received"]}/{c["written"]}' for t, c in lost.items())
                 or 'nothing it reported') + f', expected {scenario.steps} each',
              file=sys.stderr)
        return EXIT_FAILED
    print_metrics(f'{scenario.name}: {scenario.duration:g} s simulated in {wall:.1f} s wall '
                  f'(real-time factor {scenario.duration / wall:.1f}), from the bag',
                  bag_metrics(data, config))
    print(f'bag: {bag} ({sum(counts.values())} messages, {scenario.steps} per topic)')
    return EXIT_OK
