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
from quad_ftc_ros.core.params import CHANNELS, config_dir, load_model_config, ModelConfig
from quad_ftc_ros.core.scenario import load_scenario, Scenario
from quad_ftc_ros.shm import clean_zombie_segments
from quad_ftc_ros.topics import (DEFAULT_MAP, load_topic_map, resolve_topic_map, ROLE_TYPES,
                                 TopicMap)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

# node name -> module run as its own process; the recorder starts first, the plant last.
NODES = {
    'recorder': 'quad_ftc_ros.bag.recorder',
    'delay': 'quad_ftc_ros.nodes.delay',
    'fault_injector': 'quad_ftc_ros.nodes.fault_injector',
    'smc_controller': 'quad_ftc_ros.nodes.smc_controller',
    'plant': 'quad_ftc_ros.nodes.plant',
}
COMPOSED = 'composed'         # the one process of --composed
# Roles with one message per control step (every recorded role but the reference).
PER_STEP_ROLES = ['clock', 'state_in', 'state_delayed', 'effort', 'thrust_cmd', 'thrust_applied',
                  'fault_state']
DEFAULT_TOPICS = load_topic_map(DEFAULT_MAP)
RECORDED = [(spec.name, spec.type) for spec in DEFAULT_TOPICS.topics.values()]
PER_STEP_TOPICS = [DEFAULT_TOPICS.name(role) for role in PER_STEP_ROLES]
DOMAIN_IDS = range(1, 101)
LOCK_DIR = Path(tempfile.gettempdir()) / 'quad_ftc_ros'
STOP_GRACE = 5.0             # [s] a node has to exit after SIGINT before it is killed
DEFAULT_STEP_TIMEOUT = 5.0   # [s] the lockstep watchdog: longest wait for one step's command
RECORDER_GRACE = 10.0        # [s] the recorder has after the plant finished
MAX_DOMAIN_ID = 232          # the largest domain Fast DDS maps to valid ports
WALL_CLOCK_SANITY_MS = 60_000  # a stamp-to-arrival latency beyond this means sim-time stamps
STALE_AFTER = 0.1            # [s] on the wall clock, older input makes the controller fall back
HEALTH_PERIOD = 5.0          # [s] on the wall clock, between the nodes' health lines
FIRST_STATE_TIMEOUT = 30.0   # [s] without a plant, how long to wait for the source


def per_step_roles(realtime: bool) -> list[str]:
    """Roles with one message per step; on the wall clock there is no /clock."""
    return [role for role in PER_STEP_ROLES if not (realtime and role == 'clock')]


def per_step_topics(realtime: bool, topics: TopicMap = DEFAULT_TOPICS) -> list[str]:
    """Topic names with one message per step."""
    return [topics.name(role) for role in per_step_roles(realtime)]


class _NoAliasDumper(yaml.SafeDumper):
    """rcl's parameter parser refuses YAML anchors and aliases."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def write_params_file(path: Path, params: dict[str, Any]) -> None:
    """Write a ``--params-file`` that rcl accepts."""
    path.write_text(yaml.dump(params, Dumper=_NoAliasDumper, sort_keys=False))


class Interrupted(Exception):
    """SIGINT or SIGTERM reached the entry script."""


def node_parameters(scenario: Scenario, config: ModelConfig, bag: Path, *,
                    realtime: bool, compression: str = 'none',
                    step_timeout: float = DEFAULT_STEP_TIMEOUT, topic_map: str = DEFAULT_MAP,
                    no_plant: bool = False) -> dict[str, dict[str, Any]]:
    """The ``--params-file`` content of every node for a scenario."""
    vehicle = dataclasses.asdict(config.vehicle)
    common = {'use_sim_time': not realtime, 'topic_map': topic_map}
    wall = {'health_period': HEALTH_PERIOD if realtime else 0.0}
    controller = {name: dataclasses.asdict(config.controller.channel(name)) for name in CHANNELS}
    controller.update(max_tilt=config.controller.max_tilt, switching=config.controller.switching)
    faults = [dataclasses.asdict(f) for f in scenario.faults]
    metadata = {'scenario': scenario_record(scenario), 'vehicle': vehicle,
                'realtime': realtime, 'no_plant': no_plant}
    # Without the plant the source's rate is not ours: record for the scenario's duration.
    recording = ({'stop_after': scenario.duration, 'expected_messages': 0,
                  'first_state_timeout': FIRST_STATE_TIMEOUT} if no_plant else
                 {'expected_messages': scenario.steps, 'expected_roles': per_step_roles(realtime)})
    params = {
        'plant': {
            'topic_map': topic_map, 'vehicle': vehicle, 'rotor': dataclasses.asdict(config.rotor),
            'substeps': config.substeps, 'duration': scenario.duration,
            'control_rate': scenario.control_rate,
            'initial_state': [float(v) for v in scenario.initial_state], 'realtime': realtime,
            'min_subscribers': {'odom': 2, 'clock': 1}, 'step_timeout': step_timeout,
        },
        'delay': {**common, **wall, 'delay': scenario.delay_table(),
                  'min_subscribers': {'state_delayed': 2}},
        'fault_injector': {**common, **wall, 'faults': json.dumps(faults),
                           'time_origin': 'first' if realtime else 'zero',
                           'min_subscribers': {'thrust_applied': 1 if no_plant else 2,
                                               'fault_state': 1}},
        'smc_controller': {
            **common, **wall, 'vehicle': vehicle, 'controller': controller,
            'reference': dataclasses.asdict(scenario.reference),
            'control_rate': scenario.control_rate,
            'stale_after': STALE_AFTER if realtime else 0.0,
            'min_subscribers': {'effort': 1, 'thrust_cmd': 2},
        },
        'recorder': {
            **common, 'bag_path': str(bag), 'roles': list(ROLE_TYPES), **recording,
            'log_time': 'receive' if realtime else 'stamp',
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


def processes_on_domain(domain: int) -> list[int]:
    """PIDs of live processes (but this one) whose environment has ROS_DOMAIN_ID=domain."""
    wanted = f'ROS_DOMAIN_ID={domain}'.encode()
    pids = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / 'environ').read_bytes().split(b'\0')
            state = (entry / 'stat').read_text().rsplit(')', 1)[-1].split()[0]
        except OSError:
            continue
        if wanted in environ and state != 'Z':
            pids.append(int(entry.name))
    return pids


def _lock_file(domain: int):
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    return open(LOCK_DIR / f'domain-{domain}.lock', 'w')


class DomainLease:
    """A ROS_DOMAIN_ID no other run holds (a file lock per id) and no live process is on.

    The second test keeps a run off a domain where processes of an earlier run that were never
    stopped are still alive, and would answer its messages.
    """

    def __init__(self) -> None:
        ids = list(DOMAIN_IDS)
        random.shuffle(ids)
        for domain in ids:
            handle = _lock_file(domain)
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                continue
            if processes_on_domain(domain):
                handle.close()
                continue
            self.domain, self._handle = domain, handle
            return
        raise QuadFtcError(f'all ROS domain ids {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1} '
                           'are held by other runs')

    def release(self) -> None:
        """Give the id back."""
        self._handle.close()


class FixedDomain:
    """A ROS_DOMAIN_ID chosen by the user (to meet an outside source).

    Where it can, it holds a shared lock on the id, so that no private run picks it meanwhile.
    """

    def __init__(self, domain: int) -> None:
        if not 0 <= domain <= MAX_DOMAIN_ID:
            raise QuadFtcError(f'--domain {domain}: must be within 0..{MAX_DOMAIN_ID}')
        self.domain = domain
        self._handle = _lock_file(domain)
        try:
            fcntl.flock(self._handle, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:     # whoever holds it chose this domain for us
            pass

    def release(self) -> None:
        """Give the shared lock back."""
        self._handle.close()


def ros_environment(domain: int, log_dir: Path) -> dict[str, str]:
    """Environment of every process of a run: DDS on loopback, a private domain, and our Fast
    DDS defaults (msg_configs/fastdds.xml) unless the caller names a profiles file."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_LOG_DIR=str(log_dir), PYTHONUNBUFFERED='1', RCUTILS_COLORIZED_OUTPUT='0')
    env.pop('ROS_STATIC_PEERS', None)
    profiles = config_dir() / 'fastdds.xml'
    if profiles.is_file():
        env.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE', str(profiles))
    return env


def last_lines(path: Path, count: int = 5) -> list[str]:
    """The last non-empty lines of a log file."""
    try:
        lines = path.read_text(errors='replace').splitlines()
    except OSError:
        return []
    return [line for line in lines if line.strip()][-count:]


class Graph:
    """The processes of one run, supervised: one per node, or one for all (``composed``)."""

    def __init__(self, params_file: Path, run_dir: Path, env: dict[str, str],
                 nodes: list[str], *, composed: bool = False) -> None:
        self.params_file, self.run_dir, self.env, self.nodes = params_file, run_dir, env, nodes
        self.composed = composed
        self.processes: dict[str, subprocess.Popen] = {}

    def log_path(self, name: str) -> Path:
        """Where a node's stdout and stderr go."""
        return self.run_dir / f'{name}.log'

    def start(self) -> None:
        """Start the processes, each in its own session (Ctrl-C is ours to pass)."""
        commands = ({COMPOSED: ['quad_ftc_ros.composed', *self.nodes]} if self.composed else
                    {name: [NODES[name]] for name in self.nodes})
        for name, module_and_args in commands.items():
            with open(self.log_path(name), 'w') as log:
                self.processes[name] = subprocess.Popen(
                    [sys.executable, '-m', *module_and_args, '--ros-args', '--params-file',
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
              compression: str = 'none', step_timeout: float = DEFAULT_STEP_TIMEOUT,
              topics: str = DEFAULT_MAP, no_plant: bool = False,
              domain: int | None = None, composed: bool = False) -> int:
    """Run a scenario through the ROS 2 graph; return the exit status (0, 1, 2 or 130).

    ``no_plant`` (wall clock only) leaves the state to an outside source on the map's
    ``state_in`` topic and records for the scenario's duration from its first message.
    ``composed`` hosts every node in one process on one executor instead of one each.
    """
    scenario = load_scenario(scenario_name)
    config = load_model_config() if config is None else config
    if not step_timeout > 0.0:
        raise QuadFtcError(f'--step-timeout {step_timeout}: must be > 0 s')
    if no_plant and not realtime:
        raise QuadFtcError('--no-plant needs --realtime: without the plant nothing steps the '
                           'lockstep clock')
    topic_map_path = resolve_topic_map(topics).resolve()
    topic_map = load_topic_map(str(topic_map_path))
    bag = default_bag_path(scenario) if bag is None else Path(bag)
    if bag.exists():
        raise QuadFtcError(f'--bag {bag}: already exists; choose a new folder')
    bag.parent.mkdir(parents=True, exist_ok=True)
    run_dir = Path(tempfile.mkdtemp(prefix=f'quad-ftc-{scenario.name}-'))
    params_file = run_dir / 'params.yaml'
    write_params_file(params_file, node_parameters(
        scenario, config, bag.resolve(), realtime=realtime, compression=compression,
        step_timeout=step_timeout, topic_map=str(topic_map_path), no_plant=no_plant))
    lease = DomainLease() if domain is None else FixedDomain(domain)
    nodes = [name for name in NODES if not (no_plant and name == 'plant')]
    graph = Graph(params_file, run_dir, ros_environment(lease.domain, run_dir / 'ros_log'),
                  nodes, composed=composed)
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def interrupt(signum, frame):
        raise Interrupted()

    for signum in previous:
        signal.signal(signum, interrupt)
    status = EXIT_OK
    wall_start = time.monotonic()
    mode = 'lockstep' if not realtime else 'real time, no plant' if no_plant else 'real time'
    mode += ', composed (one process)' if composed else ''
    print(f'{scenario.name}: {scenario.steps} steps at {scenario.control_rate:g} Hz, {mode}, '
          f'ROS_DOMAIN_ID={lease.domain}', flush=True)
    if no_plant:
        print(f'waiting for {topic_map.name("state_in")}; recording {scenario.duration:g} s '
              'from its first message', flush=True)
    try:
        graph.start()
        finishers = ((COMPOSED,) if composed else
                     ('recorder',) if no_plant else ('plant', 'recorder'))
        status = _supervise(graph, finishers)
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
    if status == EXIT_OK and no_plant:
        status = _summarize_wall(bag, topic_map)
    elif status == EXIT_OK:
        status = _summarize(bag, scenario, config, wall, per_step_topics(realtime, topic_map))
    elif (bag / 'metadata.yaml').is_file():
        print(f'bag (partial): {bag}')
    if status == EXIT_OK and plot:
        from quad_ftc_ros.analysis.figures import plot_bags

        for path in plot_bags([bag], bag / 'figures'):
            print(f'figure: {path}')
    return status


def _supervise(graph: Graph, finishers: tuple[str, ...]) -> int:
    """Wait for the finishers (plant, recorder) to end; any other exit is a failure."""
    first_done_at = None
    while True:
        exited = graph.exited()
        for name, code in exited.items():
            if name in finishers and code == 0:
                continue
            lines = last_lines(graph.log_path(name))
            errors = [line for line in lines if '[ERROR]' in line or ' error: ' in line]
            headline = errors[-1] if errors else lines[-1] if lines else 'no log output'
            reason = 'exited' if code >= 0 else f'was killed by signal {-code}'
            print(f'node {name} {reason} (status {code}): {headline}', file=sys.stderr)
            for line in lines:
                if line != headline:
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
    from quad_ftc_ros.analysis.metrics import bag_metrics, METRIC_TOPICS
    from quad_ftc_ros.bag.reader import message_counts, read_bag
    from quad_ftc_ros.cli import print_metrics

    counts = message_counts(bag)
    data = read_bag(bag, topics=list(METRIC_TOPICS))     # decode only what the metrics use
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


def _summarize_wall(bag: Path, topic_map: TopicMap) -> int:
    """Without a plant: what arrived, how regularly, and how old each command's state was."""
    import numpy as np

    from quad_ftc_ros.bag.reader import read_bag

    data = read_bag(bag)
    source, commands = data[topic_map.name('state_in')], data[topic_map.name('thrust_cmd')]
    print(f'bag: {bag} ({sum(data.counts().values())} messages)')
    for topic, count in data.counts().items():
        print(f'  {topic:<24} {count}')
    if len(source) < 2 or len(commands) == 0:
        print(f'no state arrived on {topic_map.name("state_in")}', file=sys.stderr)
        return EXIT_FAILED
    gaps = np.diff(source.log_ns) / 1e6
    print(f'source {topic_map.name("state_in")}: {1e3 / gaps.mean():.1f} Hz, inter-arrival '
          f'jitter (std) {gaps.std():.3f} ms, largest gap {gaps.max():.1f} ms')
    answered = np.isin(commands.stamp_ns, source.stamp_ns)
    latency = (commands.log_ns[answered] - commands.stamp_ns[answered]) / 1e6
    if np.median(np.abs(latency)) > WALL_CLOCK_SANITY_MS:
        print(f'{int(answered.sum())} commands answered states whose stamps are not wall-clock '
              'time (a played bag?): no latency to measure')
    else:
        print(f'state stamp -> command at the recorder: median {np.median(latency):.2f} ms, '
              f'p99 {np.percentile(latency, 99):.2f} ms ({int(answered.sum())} commands)')
    return EXIT_OK
