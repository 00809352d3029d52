"""When a graph without a plant is ready for its source: every topic the run's nodes read has
all of its readers matched, so each node's readiness gate opens as soon as it can and a source
that starts now loses nothing to a node still starting (a fault estimator waits only
``command_wait`` for a controller that is not up yet).

The watch is a short-lived probe process on the run's domain (the entry script needs no
rclpy): it polls the domain's graph, says ``READY`` on the run's output once every count is
met, and ends; when they are not met within its timeout it says which is short, on stderr.
"""

from __future__ import annotations

import json
import subprocess
import sys

READY = 'graph ready: every node of the run is up and matched; the source may start'
TIMEOUT = 120.0     # [s] for the graph to come up (a starved machine takes tens of seconds)
PROBE_NAME = 'quad_ftc_ready'
POLL = 0.2          # [s] between looks (it runs beside the graph's start: a light touch)


def watch(env: dict[str, str], readers: dict[str, int], *, timeout: float = TIMEOUT,
          **streams) -> subprocess.Popen:
    """Start the probe on the domain of ``env`` for ``readers`` (topic -> how many
    subscribers it must have); it writes to this process's stdout and stderr unless
    ``streams`` (Popen's stdout, stderr) say otherwise."""
    request = json.dumps({'readers': readers, 'timeout': timeout})
    return subprocess.Popen([sys.executable, '-m', 'quad_ftc_ros.ros.run.ready', request],
                            env=env, stdin=subprocess.DEVNULL, **streams)


def _probe(request: dict) -> int:
    """The probe's side: poll until every topic has its readers; say so (exit 0), or say what
    is short after the timeout (exit 1)."""
    import time

    import rclpy

    rclpy.init()
    node = rclpy.create_node(PROBE_NAME)
    deadline = time.monotonic() + request['timeout']
    try:
        while True:
            rclpy.spin_once(node, timeout_sec=POLL)
            short = {topic: node.count_subscribers(topic)
                     for topic, count in request['readers'].items()
                     if node.count_subscribers(topic) < count}
            if not short:
                print(READY, flush=True)
                return 0
            if time.monotonic() > deadline:
                said = ', '.join(f'{topic} has {have} of {request["readers"][topic]}'
                                 for topic, have in sorted(short.items()))
                print(f'warning: the graph was not matched within {request["timeout"]:g} s: '
                      f'{said} subscribers', file=sys.stderr, flush=True)
                return 1
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    try:
        sys.exit(_probe(json.loads(sys.argv[1])))
    except KeyboardInterrupt:       # the run ended first
        sys.exit(130)
