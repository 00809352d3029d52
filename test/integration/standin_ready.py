"""What a sensor stand-in waits for before it publishes: a graph that is reading.

A real sensor is usually running first; a stand-in that starts at once would be answered only
once the graph's processes spin. Each node answering a parameter request (as `ros2 param list`
asks) shows that its executor runs, so its sensor queue is being read.
"""

from __future__ import annotations

import time

from rcl_interfaces.srv import ListParameters
import rclpy


def wait_for_nodes(node, names, publishers, timeout: float = 60.0) -> None:
    """Return once each node of ``names`` answered and each publisher of ``publishers``
    (publisher -> readers) has that many readers matched; raise after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    for name in names:
        client = node.create_client(ListParameters, f'/{name}/list_parameters')
        answered = False
        while not answered and time.monotonic() < deadline:
            if client.wait_for_service(timeout_sec=1.0):
                future = client.call_async(ListParameters.Request())
                rclpy.spin_until_future_complete(node, future, timeout_sec=5.0)
                answered = future.done() and future.result() is not None
        if not answered:
            raise TimeoutError(f'node {name} never answered within {timeout:g} s')
        node.destroy_client(client)
    for publisher, readers in publishers.items():
        while publisher.get_subscription_count() < readers:
            if time.monotonic() > deadline:
                raise TimeoutError(f'{publisher.topic_name}: fewer than {readers} readers')
            time.sleep(0.01)
