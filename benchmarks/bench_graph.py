"""The graph against the bare-DDS limit, measured in one run on this machine.

Each figure twice: separate processes, and composed (everything in one process, one executor).
- bare DDS: four nodes passing the graph's message types in a ring (Odometry -> Odometry ->
  WrenchStamped + JointState -> JointState -> back), same QoS and executor as the nodes;
- the graph: `quad-ftc run paper_fig4_dsf [--composed]` (lockstep, 200 Hz, recorder on): steps
  per second of the loop, real-time factor, CPU time per process;
- the ratio graph steps/s / ring loops/s: what our code and the recorder cost on top of DDS.

Every figure is the median of ROUNDS interleaved rounds (this machine's speed drifts by
~10 % over a minute); each ratio pairs the ring and the graph of one round.

Run: python benchmarks/bench_graph.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

from pathlib import Path
import re
import statistics
import subprocess
import sys
import tempfile
import time

LOOPS = 4000
RING = ('a', 'b', 'c', 'd')
MODES = ('separate', 'composed')
ROUNDS = 3


def ring_member(role: str, loops: int, done: list, finished):
    """Node ``role`` of the ring; 'a' counts finished loops in ``done`` and starts the next,
    and completes the future ``finished`` after the last.

    Returns (node, publisher that starts a loop or None)."""
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    import rclpy
    from sensor_msgs.msg import JointState

    from quad_ftc_ros.ros.qos import CONTRACT_QOS

    node = rclpy.create_node(f'ring_{role}')
    if role == 'a':
        out = node.create_publisher(Odometry, '/ring/ab', CONTRACT_QOS)

        def back(msg):
            done.append(1)
            if len(done) < loops:
                out.publish(Odometry())
            else:
                finished.set_result(True)
        node.create_subscription(JointState, '/ring/da', back, CONTRACT_QOS)
        return node, out
    if role == 'b':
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
    return node, None


def ring_process(roles: str, loops: int) -> None:
    """The ring members ``roles`` (e.g. 'a' or 'abcd') in this process on one EventsExecutor,
    spun as the nodes spin it; with 'a', time ``loops`` loops and print loops per second."""
    import rclpy
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.task import Future

    rclpy.init()
    done: list = []
    finished = Future()
    members = [ring_member(role, loops, done, finished) for role in roles]
    executor = EventsExecutor()
    for node, _ in members:
        executor.add_node(node)
    if 'a' in roles:
        node, start = members[roles.index('a')]
        deadline = time.monotonic() + 30
        while start.get_subscription_count() == 0 or node.count_publishers('/ring/da') == 0:
            executor.spin_once(timeout_sec=0.01)
            if time.monotonic() > deadline:
                raise SystemExit('ring did not match')
        end = time.monotonic() + 1.0         # every member matched and idle
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        begin = time.perf_counter()
        start.publish(start.msg_type())
        while not finished.done():
            executor.spin_until_future_complete(finished, timeout_sec=0.05)
        wall = time.perf_counter() - begin
        print(f'RING {len(done) / wall:.1f}', flush=True)
    else:
        end = time.monotonic() + 120
        while time.monotonic() < end:
            executor.spin_until_future_complete(finished, timeout_sec=0.1)
    for node, _ in members:
        node.destroy_node()
    rclpy.try_shutdown()


def measure_ring(env: dict, *, composed: bool) -> float:
    """Loops per second of the ring: four processes, or four nodes in one."""
    others = [] if composed else [
        subprocess.Popen([sys.executable, __file__, '--ring', role, str(LOOPS)], env=env)
        for role in RING[1:]]
    try:
        done = subprocess.run([sys.executable, __file__, '--ring',
                               ''.join(RING) if composed else 'a', str(LOOPS)], env=env,
                              capture_output=True, text=True, timeout=300)
    finally:
        for proc in others:
            proc.kill()
            proc.wait()
    match = re.search(r'RING ([\d.]+)', done.stdout)
    if not match:
        raise SystemExit(f'ring failed: {done.stderr.strip()[-500:]}')
    return float(match.group(1))


LOG_LINE = re.compile(r'^\[\w+\] \[(\d+\.\d+)\] \[(\w+)\]: (.*)$', re.MULTILINE)
PHASES = ('start: the command, processes, imports, nodes built',
          'discovery and readiness gates', 'the lockstep loop',
          "recorder: the last messages, bag closed", 'stop, flush, checks, summary')


def phases(logs: list[str], start: float, end: float, loop: float) -> list[float]:
    """Wall seconds of each of PHASES, from the nodes' log lines (epoch stamps)."""
    lines = [(float(t), node, text) for log in logs for t, node, text in LOG_LINE.findall(log)]
    built = max(min(t for t, n, _ in lines if n == node) for node in {n for _, n, _ in lines})
    loop_end = next(t for t, n, text in lines if n == 'plant' and text.startswith('done:'))
    closed = next(t for t, n, text in lines if n == 'recorder' and text.startswith('bag closed'))
    return [built - start, loop_end - loop - built, loop, closed - loop_end, end - closed]


def measure_graph(*, composed: bool) -> tuple[float, float, float, dict[str, float], list]:
    """(loop steps/s, loop real-time factor, whole-run real-time factor, CPU s per process,
    seconds per phase)."""
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bag'
        start, epoch = time.perf_counter(), time.time()
        done = subprocess.run([sys.executable, '-m', 'quad_ftc_ros.cli', 'run', 'paper_fig4_dsf',
                               '--bag', str(bag), *(['--composed'] if composed else [])],
                              capture_output=True, text=True, timeout=600)
        total, end = time.perf_counter() - start, time.time()
        if done.returncode != 0:
            raise SystemExit(f'graph run failed: {done.stderr.strip()[-500:]}')
        plant = (bag / 'run' / ('composed.log' if composed else 'plant.log')).read_text()
        loop = float(re.search(r'simulated in ([\d.]+) s wall', plant).group(1))
        cpu, logs = {}, []
        for log in sorted((bag / 'run').glob('*.log')):
            logs.append(log.read_text())
            match = re.search(r'cpu time ([\d.]+) s', logs[-1])
            if match:
                cpu[log.stem] = float(match.group(1))
    return 4000 / loop, 20.0 / loop, 20.0 / total, cpu, phases(logs, epoch, end, loop)


def main() -> None:
    from quad_ftc_ros.ros.run.domains import DomainLease, ros_environment

    samples: dict[str, list] = {f'{kind} {mode}': [] for kind in ('ring', 'graph')
                                for mode in MODES}
    with tempfile.TemporaryDirectory() as logs:
        for _ in range(ROUNDS):               # interleaved, so that drifts hit both alike
            for mode in MODES:
                lease = DomainLease()
                try:
                    env = ros_environment(lease.domain, Path(logs))
                    samples[f'ring {mode}'].append(measure_ring(env, composed=mode == 'composed'))
                finally:
                    lease.release()
                samples[f'graph {mode}'].append(measure_graph(composed=mode == 'composed'))
    ring = {mode: statistics.median(samples[f'ring {mode}']) for mode in MODES}
    graph = {mode: [statistics.median(run[i] for run in samples[f'graph {mode}'])
                    for i in range(3)] for mode in MODES}
    print(f'median of {ROUNDS} interleaved rounds (range in brackets)')
    print(f'{"":<34} {"separate processes":>24} {"composed":>24}')

    def row(label: str, values: dict[str, tuple[float, list[float]]], digits: int) -> None:
        cells = [f'{v:.{digits}f} [{min(r):.{digits}f}-{max(r):.{digits}f}]'
                 for v, r in (values[m] for m in MODES)]
        print(f'{label:<34} {cells[0]:>24} {cells[1]:>24}')

    row('bare DDS ring [loops/s]', {m: (ring[m], samples[f'ring {m}']) for m in MODES}, 0)
    row('graph, recorder on [steps/s]',
        {m: (graph[m][0], [r[0] for r in samples[f'graph {m}']]) for m in MODES}, 0)
    ratios = {m: [g[0] / r for g, r in zip(samples[f'graph {m}'], samples[f'ring {m}'])]
              for m in MODES}
    row('ratio graph / ring (same round)', {m: (statistics.median(ratios[m]), ratios[m])
                                            for m in MODES}, 2)
    row('real-time factor, loop',
        {m: (graph[m][1], [r[1] for r in samples[f'graph {m}']]) for m in MODES}, 2)
    row('real-time factor, whole command',
        {m: (graph[m][2], [r[2] for r in samples[f'graph {m}']]) for m in MODES}, 2)
    whole = {m: [r[2] / r[1] for r in samples[f'graph {m}']] for m in MODES}
    row('ratio whole command / loop (RTF)', {m: (statistics.median(whole[m]), whole[m])
                                             for m in MODES}, 2)
    print('where the wall time of a run goes (median of the rounds) [s]:')
    for index, label in enumerate(PHASES):
        row(f'  {label}', {m: (statistics.median(r[4][index] for r in samples[f'graph {m}']),
                               [r[4][index] for r in samples[f'graph {m}']]) for m in MODES}, 2)
    for mode in MODES:
        cpu = samples[f'graph {mode}'][-1][3]
        print(f'CPU time per process, {mode}, last round [s]: '
              + ', '.join(f'{n} {c:.2f}' for n, c in cpu.items()))


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == '--ring':
        ring_process(sys.argv[2], int(sys.argv[3]))
    else:
        main()
