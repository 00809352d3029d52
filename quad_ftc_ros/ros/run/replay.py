"""Replay a bag into one real node and compare what it publishes with what was recorded.

The node runs as its own process on a private domain; its recorded inputs are published as
the recorded bytes (what ``ros2 bag play`` does), one control step at a time in lockstep order,
and its outputs are collected and compared with another recording of the same topics.
"""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys
import tempfile
import time
from typing import NamedTuple

import numpy as np

from quad_ftc_ros.bags.diff import DEFAULT_TOLERANCE, diff_recordings, TopicReport
from quad_ftc_ros.bags.messages import failure_messages, stamp_of, values_of
from quad_ftc_ros.bags.reader import BagData, raw_messages, read_bag, TopicData
from quad_ftc_ros.core.controllers.host import preflight
from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.scenario import parse_scenario, Scenario
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.conversions import message_class
from quad_ftc_ros.ros.run.domains import DomainLease, ros_environment
from quad_ftc_ros.ros.run.params_files import node_parameters, optional_roles, write_params_file
from quad_ftc_ros.ros.run.processes import exit_report, ProcessGroup
from quad_ftc_ros.ros.topics import DEFAULT_TOPICS

STEP_TIMEOUT = 10.0     # [s] for one answer of the node
MATCH_TIMEOUT = 30.0    # [s] for the node to start and match
FAILURES = '_failures'  # the driver's result: the failure lines the node said
DIAGNOSTICS = 'diagnostics'


class ReplayError(QuadFtcError):
    """The replay could not be carried out (the node failed, stalled or never matched, or the
    bag is not a complete recording)."""


class Replay(NamedTuple):
    """What a replay found: the comparison of each output topic, and the plug-in failures
    the node reported while it was replayed (each one line; none for a good replay)."""

    reports: list[TopicReport]
    failures: list[str]


def scenario_from_bag(bag: BagData) -> Scenario:
    """The scenario a bag was recorded from, as stored in its metadata."""
    text = bag.custom_data.get('quad_ftc_ros.scenario')
    if not text:
        raise ReplayError(f'{bag.path}: no quad_ftc_ros.scenario in the bag metadata')
    record = {k: v for k, v in json.loads(text).items() if k != 'source'}
    return parse_scenario(record, f'{bag.path} metadata')


def node_io(node: str, active: bool = False, optional: tuple[str, ...] = (), *,
            estimated: bool = False, state_estimated: bool = False
            ) -> tuple[list[str], list[str]]:
    """(topics the node reads, topics it answers each step with), from the graph declaration
    and the default topic map; ``active``: the controller hosts an active law; ``optional``:
    the optional roles the scenario enables; ``estimated``: a fault estimator runs,
    ``state_estimated``: a state estimator. The sensor suite's sample topics come first (a
    step's samples go out before its announcement), then the event topics it reads (a stuck
    rotor's thrust goes out before the estimate that declares it)."""
    spec = graph.node(node)
    reads = spec.reads(active=active, estimated=estimated, state_estimated=state_estimated)
    per_step = graph.per_step_roles(optional=optional)
    inputs = [DEFAULT_TOPICS.name(role) for role in reads
              if role in graph.SAMPLE_ROLES + graph.EVENT_ROLES] + [
        DEFAULT_TOPICS.name(role) for role in reads if role in per_step]
    return inputs, [DEFAULT_TOPICS.name(role) for role in spec.writes(optional=optional)]


def sample_counts(bag_path: Path, inputs: list[str]) -> dict[str, list[int]]:
    """Per step, how many messages of each sample topic among ``inputs`` the plant published
    (its announcements, /quad/sensors_sent)."""
    topics = {DEFAULT_TOPICS.name(role): column for column, role in enumerate(graph.SAMPLE_ROLES)}
    wanted = [t for t in inputs if t in topics]
    if not wanted:
        return {}
    sent_topic = DEFAULT_TOPICS.name('sensors_sent')
    sent = read_bag(bag_path, topics=[sent_topic])[sent_topic].values['position']
    return {t: [int(n) for n in sent[:, topics[t]]] for t in wanted}


def event_counts(bag: BagData, inputs: list[str], per_step: str) -> dict[str, list[int]]:
    """Per step, how many messages of each event topic among ``inputs`` were stamped after
    the step before and at most at this step's stamp (of the per-step topic ``per_step``); a
    topic the bag lacks (recorded before it existed) has none."""
    events = {DEFAULT_TOPICS.name(role) for role in graph.EVENT_ROLES}
    steps = bag.topics[per_step].stamp_ns
    return {t: np.diff(np.searchsorted(bag.topics[t].stamp_ns, steps, side='right'),
                       prepend=0).tolist()
            for t in inputs if t in events and t in bag.topics}


def replay_node(bag_path: Path, node: str, config: ModelConfig | None, *,
                against: Path | None = None,
                tolerance: float = DEFAULT_TOLERANCE) -> Replay:
    """Feed ``node`` the inputs recorded in ``bag_path``; compare its outputs with ``against``
    (a recording that was not closed, a recovered bag, is refused: its last steps are
    missing, and a node answering the steps it has would pass on part of a run)."""
    if node not in graph.REPLAYABLE:
        raise ReplayError(f'--node {node}: not a node of the graph (one of '
                          f'{", ".join(graph.REPLAYABLE)})')
    bag = read_bag(bag_path)
    expected = bag if against is None else read_bag(against)
    for data in (bag, expected):
        _check_complete(data)
    scenario = scenario_from_bag(bag)
    config = scenario.model_config() if config is None else config
    needs = graph.node(node).runs_with
    if needs and getattr(scenario, needs) is None:
        raise ReplayError(f'--node {node}: the run of {bag_path} had no '
                          f'{needs.replace("_", " ")}')
    active = preflight(scenario.controller, config.vehicle, control_rate=scenario.control_rate,
                       state=scenario.initial_state, reference=scenario.reference).active
    inputs, outputs = node_io(node, active, optional_roles(scenario),
                              estimated=scenario.estimator is not None,
                              state_estimated=scenario.state_estimator is not None)
    events = {DEFAULT_TOPICS.name(role) for role in graph.EVENT_ROLES}
    # an event topic the bag lacks (recorded before it existed) has nothing to send
    inputs = [t for t in inputs if t not in events or t in bag.topics]
    reference = DEFAULT_TOPICS.name('reference')
    recorded = raw_messages(bag_path, inputs + [reference])
    samples = sample_counts(bag_path, inputs)
    missing = [t for t in inputs if t not in events
               and (t not in recorded or not recorded[t][1] and t not in samples)]
    if missing:
        raise ReplayError(f'{bag_path}: no {", ".join(missing)} to replay into {node}')
    samples.update(event_counts(bag, inputs, next(t for t in inputs if t not in samples
                                                  and t not in events)))
    with tempfile.TemporaryDirectory(prefix=f'quad-ftc-replay-{node}-') as tmp:
        run_dir = Path(tmp)
        params = node_parameters(scenario, config, run_dir / 'unused', realtime=False)[node]
        # Its per-step outputs wait for one subscriber each: the replay's.
        params['ros__parameters']['min_subscribers'] = {
            role: 1 for role in graph.node(node).writes(optional=optional_roles(scenario))}
        params_file = run_dir / 'params.yaml'
        write_params_file(params_file, {node: params})
        lease = DomainLease()
        env = ros_environment(lease.domain, run_dir / 'ros_log')
        group = ProcessGroup(params_file, run_dir, env, [node])
        try:
            group.start()
            try:
                got, failures = _drive(node, group, recorded, inputs, outputs, env,
                                       samples)
            finally:
                group.stop()
        finally:
            lease.release()
    return Replay(diff_recordings(expected.topics, got, outputs, tolerance), failures)


def _check_complete(bag: BagData) -> None:
    """ReplayError for a bag its recorder did not close (``quad-ftc recover`` marks it)."""
    if bag.custom_data.get('quad_ftc_ros.complete') != 'false':
        return
    effort = bag.topics.get(DEFAULT_TOPICS.name('effort'))
    have = 'part of the run' if effort is None else f'{len(effort)} steps'
    try:
        have += f' of {scenario_from_bag(bag).steps}'
    except QuadFtcError:
        pass                    # the steps it has are said all the same
    raise ReplayError(f'{bag.path}: an incomplete recording ({have}; its recorder did not '
                      'close it): replay compares complete runs only')


def _drive(node, group, recorded, inputs, outputs, env, samples
           ) -> tuple[dict[str, TopicData], list[str]]:
    """Run the lockstep exchange from a helper process on the node's domain; ``samples``:
    per step, how many messages of each sample topic go out before the per-step inputs.
    Returns the node's outputs and the plug-in failures it said on /diagnostics."""
    request = {'node': node, 'inputs': inputs, 'outputs': outputs, 'samples': samples,
               'recorded': {t: [m, [b.hex() for b in msgs]] for t, (m, msgs) in recorded.items()},
               'types': {t: _output_type(t) for t in outputs}}
    with tempfile.NamedTemporaryFile('w', suffix='.json', delete=False) as handle:
        json.dump(request, handle)
    result_file = Path(handle.name).with_suffix('.out.json')
    driver = subprocess.Popen([sys.executable, '-m', 'quad_ftc_ros.ros.run.replay', handle.name,
                               str(result_file)], env=env, stdin=subprocess.DEVNULL,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    while driver.poll() is None:
        code = group.exited().get(node)
        if code not in (None, 0):     # the plant exits 0 after its last step
            driver.kill()
            headline, _ = exit_report(group, node, code)
            raise ReplayError(f'{headline} (during the replay)')
        time.sleep(0.05)
    output = driver.stdout.read().strip()
    Path(handle.name).unlink(missing_ok=True)
    if driver.returncode != 0:
        raise ReplayError(output.splitlines()[-1] if output else 'replay driver failed')
    data = json.loads(result_file.read_text())
    result_file.unlink(missing_ok=True)
    failures = data.pop(FAILURES)
    return {topic: TopicData(entry['msgtype'], np.array(entry['stamps'], dtype=np.int64),
                             np.array(entry['stamps'], dtype=np.int64),
                             {k: np.array(v) for k, v in entry['values'].items()})
            for topic, entry in data.items()}, failures


def _output_type(topic: str) -> str:
    return next(spec.type for spec in DEFAULT_TOPICS.topics.values() if spec.name == topic)


def _run_driver(request_file: str, result_file: str) -> int:
    """The replay's own ROS side: publish recorded inputs, collect the node's answers."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from quad_ftc_ros.ros.qos import CONTRACT_QOS

    request = json.loads(Path(request_file).read_text())
    node_name, inputs, outputs = request['node'], request['inputs'], request['outputs']
    recorded = {t: (m, [bytes.fromhex(h) for h in msgs]) for t, (m, msgs) in
                request['recorded'].items()}
    rclpy.init()
    driver = rclpy.create_node('quad_ftc_replay')
    executor = SingleThreadedExecutor()
    executor.add_node(driver)
    publishers = {t: driver.create_publisher(message_class(recorded[t][0]), t, CONTRACT_QOS)
                  for t in recorded}
    received: dict[str, list] = {t: [] for t in outputs}
    subscriptions = [driver.create_subscription(message_class(request['types'][t]), t,
                                                received[t].append, CONTRACT_QOS)
                     for t in outputs]
    failures: list[str] = []
    diagnostics = DEFAULT_TOPICS[DIAGNOSTICS]
    driver.create_subscription(message_class(diagnostics.type), diagnostics.name,
                               lambda msg: failures.extend(failure_messages(msg)),
                               CONTRACT_QOS)

    def spin_until(predicate, timeout, what):
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                print(f'replay: {node_name} {what} within {timeout:g} s', flush=True)
                raise SystemExit(1)
            executor.spin_once(timeout_sec=0.01)

    spin_until(lambda: all(p.get_subscription_count() > 0 for t, p in publishers.items()
                           if t in inputs)
               and all(s.get_publisher_count() > 0 for s in subscriptions),
               MATCH_TIMEOUT, 'did not match the replay topics')
    samples = request['samples']
    per_step = [t for t in inputs if t not in samples]
    steps = len(recorded[per_step[0]][1])
    sent = {t: 0 for t in samples}            # sample messages published so far
    references = recorded.get('/quad/reference', (None, []))[1]
    for reference in references:
        publishers['/quad/reference'].publish(reference)
    answers_first = node_name == graph.PLANT     # the plant speaks first at every step
    for k in range(steps):
        if answers_first:
            spin_until(lambda: all(len(received[t]) > k for t in outputs), STEP_TIMEOUT,
                       f'published no step {k} on {", ".join(outputs)}')
        for topic, counts in samples.items():
            for data in recorded[topic][1][sent[topic]:sent[topic] + counts[k]]:
                publishers[topic].publish(data)
            sent[topic] += counts[k]
        for topic in per_step:
            publishers[topic].publish(recorded[topic][1][k])
        if not answers_first:
            spin_until(lambda: all(len(received[t]) > k for t in outputs), STEP_TIMEOUT,
                       f'did not answer step {k} on {", ".join(outputs)}')
    for publisher in publishers.values():
        publisher.wait_for_all_acked()
    executor.spin_once(timeout_sec=0.1)    # a failure said with the last answer
    result: dict = {FAILURES: failures}
    for topic, messages in received.items():
        msgtype = request['types'][topic]
        values: dict[str, list] = {}
        for msg in messages:
            for key, value in values_of(msgtype, msg).items():
                values.setdefault(key, []).append([float(v) for v in value])
        result[topic] = {'msgtype': msgtype, 'stamps': [stamp_of(m) for m in messages],
                         'values': values}
    Path(result_file).write_text(json.dumps(result))
    driver.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(_run_driver(sys.argv[1], sys.argv[2]))
