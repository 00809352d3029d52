"""What every node of the graph shares: parameters from dataclasses, QoS, start-up gate, main."""

from __future__ import annotations

import dataclasses
import signal
import sys
import time
from typing import Any, Callable, Sequence

import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.experimental.events_executor import EventsExecutor
from rcl_interfaces.msg import SetParametersResult
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from quad_ftc_ros.core.errors import ConfigError, QuadFtcError
from quad_ftc_ros.core.model import STATE_NAMES
from quad_ftc_ros.conversions import MessageError
from quad_ftc_ros.topics import DEFAULT_MAP, load_topic_map, QosSpec
from quad_ftc_ros.core.params import (CHANNELS, ChannelGains, controller_from_mapping,
                                      ControllerParams, from_mapping)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2

def declare_dataclass(node: Node, prefix: str, defaults: Any) -> Any:
    """Declare one ROS parameter per field of the frozen dataclass ``defaults``.

    Returns the dataclass built from the parameter values, validated like a YAML file; a bad
    value raises ConfigError naming the node and ``prefix.field``.
    """
    values = {}
    for field in dataclasses.fields(defaults):
        name = f'{prefix}.{field.name}'
        values[field.name] = node.declare_parameter(name, getattr(defaults, field.name)).value
    return from_mapping(type(defaults), values, f'node {node.get_name()} parameters', prefix)


def declare_controller(node: Node, prefix: str, defaults: ControllerParams) -> ControllerParams:
    """Declare ``prefix.<channel>.<gain>``, ``prefix.max_tilt`` and ``prefix.switching``."""
    data: dict[str, Any] = {}
    for channel in CHANNELS:
        gains = defaults.channel(channel)
        data[channel] = {f.name: node.declare_parameter(f'{prefix}.{channel}.{f.name}',
                                                        getattr(gains, f.name)).value
                         for f in dataclasses.fields(ChannelGains)}
    data['max_tilt'] = node.declare_parameter(f'{prefix}.max_tilt', defaults.max_tilt).value
    data['switching'] = node.declare_parameter(f'{prefix}.switching', defaults.switching).value
    return controller_from_mapping(data, f'node {node.get_name()} parameters', prefix)


def declare_state_vector(node: Node, name: str, defaults: Sequence[float]) -> list[float]:
    """A 12-entry double array parameter in the paper's state order."""
    value = list(node.declare_parameter(name, [float(v) for v in defaults]).value)
    if len(value) != len(STATE_NAMES):
        raise ConfigError(f'node {node.get_name()} parameters', name,
                          f'expected {len(STATE_NAMES)} values ({", ".join(STATE_NAMES)}), '
                          f'got {len(value)}')
    return [float(v) for v in value]


class OutputGate:
    """Holds a node's work until each of its publishers has its expected subscribers.

    In lockstep a message published before its readers are matched is lost and the loop
    stalls, so a node acts only once the ones it feeds are listening. The expected counts come
    from ``min_subscribers.<output>`` parameters (0: do not wait, the default when run alone).
    """

    def __init__(self, node: Node, publishers: dict[str, Any]) -> None:
        self.node = node
        self.required = {
            name: (publisher, node.declare_parameter(f'min_subscribers.{name}', 0).value)
            for name, publisher in publishers.items()}
        self.open = False
        self.pending: list[tuple[Callable[[Any], None], Any]] = []
        # A steady clock: with use_sim_time, sim time stands still until the loop runs.
        self.timer = node.create_timer(0.01, self._drain,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def is_open(self) -> bool:
        """True once every output has its subscribers (and from then on)."""
        if not self.open:
            self.open = all(publisher.get_subscription_count() >= count
                            for publisher, count in self.required.values())
            if self.open:
                self.timer.cancel()
        return self.open

    def submit(self, handler: Callable[[Any], None], msg: Any) -> None:
        """Run ``handler(msg)`` now if open, else once the gate opens, in arrival order."""
        if self.pending or not self.is_open():
            self.pending.append((handler, msg))
            self._drain()
            return
        handler(msg)

    def _drain(self) -> None:
        if not self.pending or not self.is_open():
            return
        pending, self.pending = self.pending, []
        for handler, msg in pending:
            handler(msg)


def qos_profile(spec: QosSpec) -> QoSProfile:
    """The rclpy QoS profile of a topic map's QosSpec."""
    return QoSProfile(
        reliability=(ReliabilityPolicy.RELIABLE if spec.reliability == 'reliable'
                     else ReliabilityPolicy.BEST_EFFORT),
        history=HistoryPolicy.KEEP_ALL if spec.history == 'keep_all' else HistoryPolicy.KEEP_LAST,
        depth=spec.depth,
        durability=(DurabilityPolicy.VOLATILE if spec.durability == 'volatile'
                    else DurabilityPolicy.TRANSIENT_LOCAL))


# Nothing may be lost: reliable and KEEP_ALL (the QosSpec defaults), so a reader that falls
# behind (the recorder on a busy machine) slows its writer instead of losing old samples.
CONTRACT_QOS = qos_profile(QosSpec())


class QuadNode(Node):
    """A node of the graph: topics by role from its topic map; it may ``finish`` on its own."""

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.exit_status: int | None = None
        self.on_finish: Callable[[], None] = lambda: None   # set by run_nodes
        self.at_exit: list[Callable[[], None]] = []         # run by run_nodes before flushing
        self.rejected = 0      # input messages refused as unusable
        self.topic_map = load_topic_map(self.declare_parameter('topic_map', DEFAULT_MAP).value)

    def convert(self, convert: Callable[[Any], Any], msg: Any, topic: str) -> Any | None:
        """``convert(msg)``, or None after a throttled warning naming topic and field."""
        try:
            return convert(msg)
        except MessageError as exc:
            self.rejected += 1
            self.get_logger().warn(f'{topic} rejected: {exc}', throttle_duration_sec=1.0)
            return None

    def publisher(self, role: str, msg_type: Any):
        """A publisher on the topic, with the QoS, that the map gives ``role``."""
        spec = self.topic_map[role]
        return self.create_publisher(msg_type, spec.name, qos_profile(spec.qos))

    def subscription(self, role: str, msg_type: Any, callback: Callable[[Any], None], **kwargs):
        """A subscription on the topic, with the QoS, that the map gives ``role``."""
        spec = self.topic_map[role]
        return self.create_subscription(msg_type, spec.name, callback, qos_profile(spec.qos),
                                        **kwargs)

    def finish(self, status: int, message: str) -> None:
        """Ask the main loop to stop with ``status``; ``message`` is logged once."""
        if self.exit_status is None:
            log = self.get_logger().info if status == EXIT_OK else self.get_logger().error
            log(message)
            self.exit_status = status
            self.on_finish()

    def flush(self, timeout: float = 2.0) -> None:
        """Wait (``timeout`` in all) until every reliable message published is acknowledged.

        A reader whose process was killed stays matched until its lease ends and never
        acknowledges, hence one deadline for all publishers.
        """
        deadline = time.monotonic() + timeout
        for publisher in self.publishers:
            left = deadline - time.monotonic()
            if left <= 0.0 or not publisher.wait_for_all_acked(Duration(seconds=left)):
                break


class InputHealth:
    """On the wall clock: input rate, age of the newest input and stamp-to-publish latency.

    Logged every ``health_period`` seconds (parameter; 0 = off, the lockstep default, where
    stamps are sim time and an age means nothing), and once more for the last window when the
    node stops, so that a run shorter than the period reports too.
    """

    def __init__(self, node: QuadNode, topic: str) -> None:
        self.node, self.topic = node, topic
        self.period = float(node.declare_parameter('health_period', 0.0).value)
        self.window_start = time.monotonic()
        self.count = 0
        self.newest_stamp: int | None = None
        self.last_arrival: float | None = None    # time.monotonic() of the newest input
        self.latencies_ms: list[float] = []
        if self.period > 0.0:
            self.timer = node.create_timer(self.period, self.report,
                                           clock=Clock(clock_type=ClockType.STEADY_TIME))
            node.at_exit.append(self.report)

    def received(self, stamp_ns: int) -> None:
        """An input with this header stamp arrived."""
        self.count += 1
        self.newest_stamp = stamp_ns
        self.last_arrival = time.monotonic()

    def answered(self, stamp_ns: int) -> None:
        """An output for the input of this stamp is being published now."""
        if self.period > 0.0:
            self.latencies_ms.append((time.time_ns() - stamp_ns) / 1e6)

    def report(self) -> None:
        """One health line, then start a new window."""
        if self.newest_stamp is None:
            self.node.get_logger().warn(f'health: no input on {self.topic} yet')
            return
        age = (time.time_ns() - self.newest_stamp) / 1e6
        window = max(time.monotonic() - self.window_start, 1e-9)
        line = (f'health: {self.topic} {self.count / window:.1f} Hz, newest input '
                f'{age:.1f} ms old')
        if self.latencies_ms:
            line += (f', stamp-to-publish latency median {np.median(self.latencies_ms):.2f} ms, '
                     f'p99 {np.percentile(self.latencies_ms, 99):.2f} ms')
        self.node.get_logger().info(line)
        self.window_start = time.monotonic()
        self.count = 0
        self.latencies_ms = []


def run_node(factory: Callable[[], QuadNode], args: Sequence[str] | None = None) -> int:
    """The main of every node: init, spin until done or signalled, flush, shut down.

    SIGINT and SIGTERM end the loop between callbacks, so the node can still flush what it
    published; bad parameters end it with one line and exit status 2.
    """
    return run_nodes([factory], args)


def run_nodes(factories: Sequence[Callable[[], QuadNode]], args: Sequence[str] | None = None,
              *, finishers: Sequence[str] | None = None) -> int:
    """``run_node`` for several nodes in one process, on one executor (composed mode).

    Spins until every node named in ``finishers`` (default: all) has finished, any node
    failed, or a signal came; the status is the first failure's, else 0.
    """
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as exc:      # e.g. a --params-file rcl cannot parse
        print(f'[{_program()}] error: {str(exc).splitlines()[0]}', file=sys.stderr, flush=True)
        return EXIT_BAD_INPUT
    stop = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda number, frame: stop.append(number))
    nodes: list[QuadNode] = []
    status = EXIT_OK
    try:
        for factory in factories:
            nodes.append(factory())
        waited = [n for n in nodes if finishers is None or n.get_name() in finishers]
        done = Future()

        def check_done() -> None:
            if not done.done() and (_failed(nodes) or
                                    all(n.exit_status is not None for n in waited)):
                done.set_result(True)
        def check_stop() -> None:
            if stop and not done.done():
                done.set_result(True)
        for node in nodes:
            node.on_finish = check_done
        # EventsExecutor.spin() busy-loops and ignores signals in this rclpy build;
        # spin_until_future_complete idles cheaply and runs the events in C++ without a Python
        # loop per message, but returns on its timeout only when idle: a busy loop sees a
        # signal through this timer.
        nodes[0].create_timer(0.05, check_stop, clock=Clock(clock_type=ClockType.STEADY_TIME))
        executor = EventsExecutor()
        for node in nodes:
            executor.add_node(node)
        while not stop and not done.done():
            executor.spin_until_future_complete(done, timeout_sec=0.05)
        status = _failed(nodes) or EXIT_OK
        nodes[-1].get_logger().info(f'cpu time {time.process_time():.2f} s'
                                    + (' (all nodes of this process)' if len(nodes) > 1 else ''))
        for node in nodes:
            for last_words in node.at_exit:
                last_words()
            node.flush()
    except QuadFtcError as exc:
        print(f'[{_node_name(nodes, factories)}] error: {exc}', file=sys.stderr, flush=True)
        status = EXIT_BAD_INPUT
    except ParameterException as exc:     # a parameter of the wrong type
        print(f'[{_node_name(nodes, factories)}] error: parameter {exc}', file=sys.stderr,
              flush=True)
        status = EXIT_BAD_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
    return status


def _failed(nodes: Sequence[QuadNode]) -> int | None:
    """The exit status of the first node that failed, if any."""
    return next((n.exit_status for n in nodes if n.exit_status not in (None, EXIT_OK)), None)


def _node_name(nodes: Sequence[QuadNode], factories: Sequence[Callable]) -> str:
    """Who reports an error: the node of a one-node process once built, else the program
    (a parameter error names its node itself)."""
    return nodes[0].get_name() if len(nodes) == len(factories) == 1 else _program()


def _program() -> str:
    return sys.argv[0].rsplit('/', 1)[-1].removesuffix('.py') if sys.argv else 'node'


def on_parameter_change(node: Node, handler: Callable[[dict[str, Any]], str | None]) -> None:
    """Check (and apply) run-time parameter changes: ``handler`` returns a refusal or None.

    A refused change is not applied; ``ros2 param set`` shows the reason.
    """
    def callback(params: list[Parameter]) -> SetParametersResult:
        try:
            reason = handler({p.name: p.value for p in params})
        except QuadFtcError as exc:
            reason = str(exc)
        if reason:
            node.get_logger().warn(f'parameter change refused: {reason}')
        return SetParametersResult(successful=not reason, reason=reason or '')

    node.add_on_set_parameters_callback(callback)


def nested(flat: dict[str, Any], prefix: str) -> dict[str, Any]:
    """``{'prefix.a.b': v}`` -> ``{'a': {'b': v}}`` for the names under ``prefix``."""
    out: dict[str, Any] = {}
    for name, value in flat.items():
        if not name.startswith(prefix + '.'):
            continue
        *parents, leaf = name[len(prefix) + 1:].split('.')
        level = out
        for parent in parents:
            level = level.setdefault(parent, {})
        level[leaf] = value
    return out


def refuse_all(name: str) -> Callable[[dict[str, Any]], str]:
    """A handler for nodes whose parameters are fixed once they run."""
    return lambda changes: f'{", ".join(changes)}: the {name} parameters are fixed while it runs'
