"""What `quad-ftc run` shows under a node's failure line: its warnings and errors first, its
other lines only where it logged none."""

from __future__ import annotations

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
