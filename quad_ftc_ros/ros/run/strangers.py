"""Strangers on a shared ROS domain: before a run on a domain the user chose (``--domain``),
look for nodes that already publish one of the run's topics or carry one of its node names.

The look is a short-lived probe process on that domain (so the entry script needs no rclpy):
it waits for discovery, then lists the domain's nodes and every publisher of the run's topics.
"""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Sequence

from quad_ftc_ros.core.errors import QuadFtcError

# [s] for the probe to hear the domain's participants: one that is up answers a newcomer
# at once most of the time, but only its own announcement (every 3 s) never fails to come
DISCOVERY_WAIT = 3.5
PROBE_NAME = 'quad_ftc_probe'


def find_strangers(env: dict[str, str], topics: Sequence[str], nodes: Sequence[str],
                   *, expected_publishers: Sequence[str] = ()) -> list[str]:
    """What is already on the domain of ``env``: one sentence per stranger (a publisher on one
    of ``topics`` but ``expected_publishers``, a node with one of the ``nodes`` names)."""
    request = json.dumps({'topics': list(topics), 'wait': DISCOVERY_WAIT})
    try:
        done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.ros.run.strangers', request],
                              env=env, capture_output=True, text=True,
                              timeout=DISCOVERY_WAIT + 30)
        found = json.loads(done.stdout.strip().splitlines()[-1])
    except (subprocess.TimeoutExpired, ValueError, IndexError):
        raise QuadFtcError(f'ROS_DOMAIN_ID={env.get("ROS_DOMAIN_ID")}: the probe for other '
                           'nodes on the domain did not answer') from None
    domain = env.get('ROS_DOMAIN_ID')
    ours = {f'/{name}' for name in nodes}
    sentences = [f'a node named {name} is already on domain {domain}'
                 for name in found['nodes'] if name in ours]
    for topic, owners in found['publishers'].items():
        if topic in expected_publishers:
            continue
        for owner in owners:
            sentences.append(f'{topic} already has a publisher on domain {domain}: node {owner}')
    return sentences


def _probe(request: dict) -> dict:
    """The probe's side: the domain's node names and each topic's publishing nodes."""
    import time

    import rclpy

    rclpy.init()
    node = rclpy.create_node(PROBE_NAME)
    deadline = time.monotonic() + request['wait']
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    names = sorted({f'{ns.rstrip("/")}/{name}' for name, ns in
                    node.get_node_names_and_namespaces() if name != PROBE_NAME})
    publishers = {}
    for topic in request['topics']:
        owners = sorted({f'{info.node_namespace.rstrip("/")}/{info.node_name}'
                         for info in node.get_publishers_info_by_topic(topic)
                         if info.node_name != PROBE_NAME})
        if owners:
            publishers[topic] = owners
    node.destroy_node()
    rclpy.try_shutdown()
    return {'nodes': names, 'publishers': publishers}


if __name__ == '__main__':
    print(json.dumps(_probe(json.loads(sys.argv[1]))))
