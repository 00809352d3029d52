"""The graph against the bare-DDS limit, measured in one run on this machine.

- bare DDS: four processes passing the graph's message types in a ring (Odometry -> Odometry ->
  WrenchStamped + JointState -> JointState -> back), same QoS and executor as the nodes;
- the graph: `quad-ftc run paper_fig4_dsf` (lockstep, 200 Hz, recorder on): steps per second of
  the loop, real-time factor, CPU time per node;
- the ratio graph steps/s / ring loops/s: what our code and the recorder cost on top of DDS.

Run: python benchmarks/bench_graph.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

import os
from pathlib import Path
import re
import subprocess
import sys
import tempfile
import time

LOOPS = 4000
RING = ('a', 'b', 'c', 'd')


def ring_node(role: str, loops: int) -> None:
    """One process of the ring; 'a' starts each loop and reports loops per second."""
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.experimental.events_executor import EventsExecutor
    from sensor_msgs.msg import JointState

    from quad_ftc_ros.nodes.common import CONTRACT_QOS

    rclpy.init()
    node = rclpy.create_node(f'ring_{role}')
    done = []
    if role == 'a':
        out = node.create_publisher(Odometry, '/ring/ab', CONTRACT_QOS)
        start = []

        def back(msg):
            done.append(1)
            if len(done) < loops:
                out.publish(Odometry())
        node.create_subscription(JointState, '/ring/da', back, CONTRACT_QOS)
    elif role == 'b':
        out = node.create_publisher(Odometry, '/ring/bc', CONTRACT_QOS)
        node.create_subscription(Odometry, '/ring/ab', lambda m: out.publish(Odometry()),
                                 CONTRACT_QOS)
    elif role == 'c':
        wrench = node.create_publisher(WrenchStamped, '/ring/c_wrench', CONTRACT_QOS)
        out = node.create_publisher(JointState, '/ring/cd', CONTRACT_QOS)

        def both(msg):
            wrench.publish(WrenchStamped())
            out.publish(JointState(effort=[1.0, 2.0, 3.0, 4.0]))
        node.create_subscription(Odometry, '/ring/bc', both, CONTRACT_QOS)
    else:
        out = node.create_publisher(JointState, '/ring/da', CONTRACT_QOS)
        node.create_subscription(JointState, '/ring/cd',
                                 lambda m: out.publish(JointState(effort=list(m.effort))),
                                 CONTRACT_QOS)
    executor = EventsExecutor()
    executor.add_node(node)
    if role == 'a':
        deadline = time.monotonic() + 30
        while out.get_subscription_count() == 0 or node.count_publishers('/ring/da') == 0:
            executor.spin_once(timeout_sec=0.01)
            if time.monotonic() > deadline:
                raise SystemExit('ring did not match')
        time.sleep(1.0)                      # every process matched and idle
        begin = time.perf_counter()
        out.publish(Odometry())
        while len(done) < loops:
            executor.spin_once(timeout_sec=1.0)
        wall = time.perf_counter() - begin
        print(f'RING {loops / wall:.1f}', flush=True)
    else:
        end = time.monotonic() + 120
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()


def measure_ring(env: dict) -> float:
    """Loops per second of the four-process ring."""
    others = [subprocess.Popen([sys.executable, __file__, '--ring', role, str(LOOPS)], env=env)
              for role in RING[1:]]
    try:
        done = subprocess.run([sys.executable, __file__, '--ring', 'a', str(LOOPS)], env=env,
                              capture_output=True, text=True, timeout=300)
    finally:
        for proc in others:
            proc.kill()
            proc.wait()
    match = re.search(r'RING ([\d.]+)', done.stdout)
    if not match:
        raise SystemExit(f'ring failed: {done.stderr.strip()[-500:]}')
    return float(match.group(1))


def measure_graph() -> tuple[float, float, float, dict[str, float]]:
    """(loop steps/s, loop real-time factor, whole-run real-time factor, CPU s per node)."""
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bag'
        start = time.perf_counter()
        done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', 'paper_fig4_dsf',
                               '--bag', str(bag)], capture_output=True, text=True, timeout=600)
        total = time.perf_counter() - start
        if done.returncode != 0:
            raise SystemExit(f'graph run failed: {done.stderr.strip()[-500:]}')
        plant = (bag / 'run' / 'plant.log').read_text()
        loop = float(re.search(r'simulated in ([\d.]+) s wall', plant).group(1))
        cpu = {}
        for log in sorted((bag / 'run').glob('*.log')):
            match = re.search(r'cpu time ([\d.]+) s', log.read_text())
            if match:
                cpu[log.stem] = float(match.group(1))
    return 4000 / loop, 20.0 / loop, 20.0 / total, cpu


def main() -> None:
    from quad_ftc_ros.launch import DomainLease

    lease = DomainLease()
    env = {**os.environ, 'ROS_DOMAIN_ID': str(lease.domain),
           'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    ring = measure_ring(env)
    lease.release()
    steps, loop_rtf, run_rtf, cpu = measure_graph()
    print(f'bare DDS ring (4 processes, EventsExecutor): {ring:8.1f} loops/s')
    print(f'graph, paper_fig4_dsf, recorder on:          {steps:8.1f} steps/s')
    print(f'ratio graph / ring:                          {steps / ring:8.2f}')
    print(f'real-time factor, loop / whole run:          {loop_rtf:8.2f} / {run_rtf:.2f}')
    print('CPU time per node [s]: ' + ', '.join(f'{n} {c:.2f}' for n, c in cpu.items()))


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == '--ring':
        ring_node(sys.argv[2], int(sys.argv[3]))
    else:
        main()
