"""The main of every node process: init, spin until done or signalled, flush, shut down."""

from __future__ import annotations

import faulthandler
import gc
import os
import signal
import sys
import threading
import time
from typing import Callable, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from quad_ftc_ros.core.errors import EXIT_BAD_INPUT, EXIT_OK, QuadFtcError, STACK_SIGNAL
from quad_ftc_ros.ros.nodes.base import QuadNode

TEARDOWN_LIMIT = 6.0     # [s] from the flush (at most 2 s) to the end of rclpy's shutdown


def run_node(factory: Callable[[], QuadNode], args: Sequence[str] | None = None) -> int:
    """The main of every node: init, spin until done or signalled, flush, shut down.

    SIGINT and SIGTERM end the loop between callbacks, so the node can still flush what it
    published; bad parameters end it with one line and exit status 2.
    """
    return spin_nodes([factory], args)


def register_stack_dump() -> None:
    """On STACK_SIGNAL, write every thread's stack to stderr (the node's log): from C, so it
    answers even where the process is stuck in a call that holds the GIL and no Python
    handler (SIGINT's, the teardown watch) can run."""
    faulthandler.register(STACK_SIGNAL, all_threads=True)


def spin_nodes(factories: Sequence[Callable[[], QuadNode]], args: Sequence[str] | None = None,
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
    register_stack_dump()
    stop = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda number, frame: stop.append(number))
    nodes: list[QuadNode] = []
    status = EXIT_OK
    teardown = executor = None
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
        # What was built to start (modules, the node, its plug-in) lives to the end: moved out
        # of the collector's reach, a full collection scans only what the run makes since, not
        # ~55 ms of startup objects in the middle of a wall-clock step
        gc.freeze()
        while not stop and not done.done():
            executor.spin_until_future_complete(done, timeout_sec=0.05)
        status = _failed(nodes) or EXIT_OK
        nodes[-1].get_logger().info(f'cpu time {time.process_time():.2f} s'
                                    + (' (all nodes of this process)' if len(nodes) > 1 else ''))
        for node in nodes:
            for last_words in node.at_exit:
                last_words()
        teardown = TeardownWatch(_node_name(nodes, factories), status, TEARDOWN_LIMIT)
        for node in nodes:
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
        if teardown is None:     # a bad parameter, a signal while starting
            teardown = TeardownWatch(_node_name(nodes, factories), status, TEARDOWN_LIMIT)
        teardown.status = status
        if executor is not None:
            # Before the nodes: it holds their entities in use while they stay registered.
            teardown.enter('executor shutdown')
            executor.shutdown(timeout_sec=TEARDOWN_LIMIT)
            executor = None
        teardown.enter('destroy_node')
        for node in reversed(nodes):
            node.destroy_node()
        teardown.enter('rclpy shutdown')
        rclpy.try_shutdown()
        teardown.cancel()
    return status


class TeardownWatch:
    """Ends the process with its status if the middleware's teardown stalls past ``limit``.

    By then the node has published, flushed and (the recorder) closed its bag: nothing is
    lost, and a process left waiting on DDS would hold the whole run. A busy machine has
    seen a finished node not exit in 10 s.
    """

    def __init__(self, who: str, status: int, limit: float) -> None:
        self.who, self.status, self.limit = who, status, limit
        self.stage = 'flush'
        self.timer = threading.Timer(limit, self._give_up)
        self.timer.daemon = True
        self.timer.start()

    def enter(self, stage: str) -> None:
        self.stage = stage

    def cancel(self) -> None:
        self.timer.cancel()

    def _give_up(self) -> None:
        print(f'[{self.who}] teardown stalled {self.limit:g} s (in {self.stage}): exiting '
              f'with status {self.status} without it', file=sys.stderr, flush=True)
        sys.stdout.flush()
        os._exit(self.status)


def _failed(nodes: Sequence[QuadNode]) -> int | None:
    """The exit status of the first node that failed, if any."""
    return next((n.exit_status for n in nodes if n.exit_status not in (None, EXIT_OK)), None)


def _node_name(nodes: Sequence[QuadNode], factories: Sequence[Callable]) -> str:
    """Who reports an error: the node of a one-node process once built, else the program
    (a parameter error names its node itself)."""
    return nodes[0].get_name() if len(nodes) == len(factories) == 1 else _program()


def _program() -> str:
    return sys.argv[0].rsplit('/', 1)[-1].removesuffix('.py') if sys.argv else 'node'


