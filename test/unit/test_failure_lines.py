"""What `quad-ftc run` shows under a node's failure line: its warnings and errors first, its
other lines only where it logged none."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

from quad_ftc_ros.ros.run import processes
from quad_ftc_ros.ros.run.processes import exit_report, ProcessGroup

INFO = '[INFO] [1.0] [recorder]: recording 10 topics to bags/x'
WARN = '[WARN] [2.0] [recorder]: bag not closed (No space left on device): ...'
ERROR = '[ERROR] [3.0] [recorder]: disk full in /mnt: 1.2 MB of the bag on it'
CPU = '[INFO] [4.0] [recorder]: cpu time 0.70 s'


def group_with_log(tmp_path, lines):
    group = ProcessGroup(tmp_path / 'params.yaml', tmp_path, {}, ['recorder'])
    group.log_path('recorder').write_text('\n'.join(lines) + '\n')
    return group


def test_under_a_failure_only_its_warnings_and_errors_are_shown(tmp_path):
    group = group_with_log(tmp_path, [INFO, WARN, ERROR, CPU])
    headline, shown = exit_report(group, 'recorder', 1)
    assert headline == f'node recorder exited (status 1): {ERROR}'
    assert shown == [WARN]
    headline, shown = exit_report(group, 'recorder', -9)
    assert headline == f'node recorder was killed by SIGKILL: {ERROR}'
    assert shown == [WARN]


def test_a_node_that_warned_of_nothing_shows_its_last_lines(tmp_path):
    group = group_with_log(tmp_path, [INFO, CPU])
    headline, shown = exit_report(group, 'recorder', -9)
    assert headline == 'node recorder was killed by SIGKILL (no error in its log)'
    assert shown == [INFO, CPU]


def test_a_stopped_node_is_given_longer_than_its_own_teardown_limit_before_it_is_killed():
    # A node sees SIGINT within 0.05 s and ends itself TEARDOWN_LIMIT after its flush begins;
    # a kill before that (a 5 s grace under two busy loops) reports a kill nothing needed
    from quad_ftc_ros.ros.nodes.main import TEARDOWN_LIMIT
    from quad_ftc_ros.ros.run.processes import STOP_GRACE
    assert STOP_GRACE >= TEARDOWN_LIMIT + 1.0


HUNG_NODE = '''\
import re
import signal
import sys

from quad_ftc_ros.ros.nodes.main import register_stack_dump

if sys.argv[1] == 'dump':
    register_stack_dump()
signal.signal(signal.SIGINT, lambda number, frame: None)
print('stuck from here', flush=True)
re.match(r'(a+)+$', 'a' * 64 + 'b')      # one C call that holds the GIL for ever
'''


def start_hung_node(tmp_path, dump: str) -> ProcessGroup:
    script = tmp_path / 'hung.py'
    script.write_text(HUNG_NODE)
    group = ProcessGroup(tmp_path / 'params.yaml', tmp_path, {}, ['recorder'])
    log = group.log_path('recorder')
    with open(log, 'w') as out:
        group.processes['recorder'] = subprocess.Popen(
            [sys.executable, str(script), dump], stdout=out, stderr=subprocess.STDOUT)
    while 'stuck from here' not in log.read_text():       # (its dump is registered by then)
        assert group.processes['recorder'].poll() is None, log.read_text()
        time.sleep(0.02)
    return group


def test_a_node_stuck_holding_the_gil_is_killed_saying_where_it_was(tmp_path, monkeypatch):
    # Python's own handlers (SIGINT's, the teardown watch) cannot run there: the stack comes
    # from faulthandler, in C; without it the kill names no place
    monkeypatch.setattr(processes, 'STOP_GRACE', 0.2)
    group = start_hung_node(tmp_path, 'dump')
    group.stop()
    assert group.processes['recorder'].returncode == -signal.SIGKILL
    killed, = group.killed
    assert re.fullmatch(r'recorder \(stuck in re/__init__\.py:\d+ in match\)', killed), \
        group.log_path('recorder').read_text()
    (tmp_path / 'silent').mkdir()
    silent = start_hung_node(tmp_path / 'silent', 'no dump')
    silent.stop()
    assert silent.killed == ['recorder']


def test_the_innermost_frame_is_the_current_threads():
    dump = ('Thread 0x00007f01 (most recent call first):\n'
            '  File "/usr/lib/python3.11/threading.py", line 324 in wait\n\n'
            'Current thread 0x00007f02 (most recent call first):\n'
            '  File "/venv/rclpy/executors.py", line 77 in shutdown\n'
            '  File "/repo/quad_ftc_ros/ros/nodes/main.py", line 120 in spin_nodes\n')
    assert processes.innermost_frame(dump) == 'rclpy/executors.py:77 in shutdown'
    first_only = dump.split('\n\n')[0]
    assert processes.innermost_frame(first_only) == 'python3.11/threading.py:324 in wait'
    assert processes.innermost_frame('hanging\n') is None
