"""Which Fast DDS files in /dev/shm belong to nobody: the rule the clean-up after a killed run
and the tests' leftover counts share (ros.run.shm)."""

from __future__ import annotations

from quad_ftc_ros.ros.run.shm import zombie_files


def test_a_port_semaphore_belongs_to_whoever_uses_its_port_segment(tmp_path):
    """Another ROS graph on the machine keeps a port segment mapped while it runs; the port's
    semaphore is opened only for a moment at a time, so no process holds it, yet it is that
    graph's until the segment is unused."""
    segment = tmp_path / 'fastrtps_port7003'
    semaphore = tmp_path / 'sem.fastrtps_port7003_mutex'
    own = tmp_path / 'fastrtps_0f3a9b2c4d5e6f70'
    for path in (segment, semaphore, own):
        path.write_bytes(b'\0' * 64)
    with open(segment, 'rb'):                  # the other graph, using the port
        assert {p.name for p in zombie_files(tmp_path, min_age=0.0)} == {own.name}
    assert {p.name for p in zombie_files(tmp_path, min_age=0.0)} == {
        segment.name, semaphore.name, own.name}
    segment.unlink()                           # a semaphore whose segment is gone is nobody's
    assert semaphore.name in {p.name for p in zombie_files(tmp_path, min_age=0.0)}


def test_a_file_younger_than_the_minimum_age_is_never_taken(tmp_path):
    (tmp_path / 'fastrtps_young').write_bytes(b'\0')
    assert zombie_files(tmp_path) == []
    assert [p.name for p in zombie_files(tmp_path, min_age=0.0)] == ['fastrtps_young']


def test_the_clean_up_says_what_happened_and_names_a_kill_only_when_there_was_one():
    from quad_ftc_ros.ros.run.processes import cleanup_notice, killed_notice

    quiet = cleanup_notice(15, [])
    assert quiet == 'removed 15 Fast DDS shared-memory files that no live process used'
    assert 'kill' not in quiet
    assert cleanup_notice(1, ['plant']) == ('removed 1 Fast DDS shared-memory file that no '
                                            'live process used (the run killed plant at its '
                                            'end)')
    # with no file removed, the kill alone (each node named with where it was stuck)
    assert killed_notice(['plant', 'recorder (stuck in re/__init__.py:166 in match)']) == (
        'the run killed plant, recorder (stuck in re/__init__.py:166 in match) at its end')
