"""``quad-ftc play``: publish a bag's messages on the wall clock with their recorded spacing.

What ``ros2 bag play`` does: the recorded bytes go out as they were recorded, each topic on a
reliable publisher (which best-effort subscribers match too), message i at
(log_i - log_0) / rate after the start. Stamps are left as recorded.
"""

from __future__ import annotations

import os
from pathlib import Path
import time
from typing import Sequence

from quad_ftc_ros.bags.reader import bag_messages
from quad_ftc_ros.core.errors import QuadFtcError

MATCH_TIMEOUT = 30.0   # [s] with --wait, for every topic to have a subscriber


def play_bag(path: Path, *, rate: float = 1.0, topics: Sequence[str] | None = None,
             wait: int = 0) -> int:
    """Publish the bag's messages; return how many were published.

    ``wait`` > 0: first wait until every topic has that many subscribers (a late subscriber
    misses what was published before it matched).
    """
    if not rate > 0.0:
        raise QuadFtcError(f'--rate {rate}: must be > 0')
    types, messages = bag_messages(path, topics)
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import rclpy

    from quad_ftc_ros.ros.conversions import message_class
    from quad_ftc_ros.ros.qos import CONTRACT_QOS

    rclpy.init()
    node = rclpy.create_node('quad_ftc_play')
    try:
        publishers = {topic: node.create_publisher(message_class(msgtype), topic, CONTRACT_QOS)
                      for topic, msgtype in types.items()}
        deadline = time.monotonic() + MATCH_TIMEOUT
        while not all(p.get_subscription_count() >= wait for p in publishers.values()):
            if time.monotonic() > deadline:
                short = [t for t, p in publishers.items() if p.get_subscription_count() < wait]
                raise QuadFtcError(f'--wait {wait}: fewer subscribers on {", ".join(short)} '
                                   f'after {MATCH_TIMEOUT:g} s')
            time.sleep(0.01)
        start = time.monotonic()
        first = messages[0][0] if messages else 0
        for log_ns, topic, data in messages:
            due = start + (log_ns - first) / 1e9 / rate
            delay = due - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            publishers[topic].publish(data)
        for publisher in publishers.values():
            publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=5.0))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return len(messages)
