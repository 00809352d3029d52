"""The run's count check on the wall clock: the controller's stale-input fallback adds commands
stamped between the steps (and the fault injector forwards each); those are said, and every
step must still have its own message on every per-step topic."""

from __future__ import annotations

import json
from pathlib import Path

from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from quad_ftc_ros.bags.reader import bag_metadata
from quad_ftc_ros.core.errors import EXIT_FAILED, EXIT_OK
from quad_ftc_ros.core.scenario import load_scenario
from quad_ftc_ros.core.vehicle import load_model_config
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.run.golden import golden_dir
from quad_ftc_ros.ros.run.summary import summarize
from quad_ftc_ros.ros.topics import DEFAULT_TOPICS, per_step_topics

GOLDEN = 'nominal'
FALLBACK = tuple(DEFAULT_TOPICS.name(role) for role in graph.FALLBACK_ROLES)
TYPES = get_typestore(Stores.ROS2_JAZZY)
OFF_STEP_NS = 2_500_000          # half a period after a step: on none of them
DROPPED_STEP = 1234


def edited_copy(target: Path, *, extra_after: set[int], drop_step: int | None = None) -> Path:
    """The golden bag with a copy of each fallback topic's message of every step in
    ``extra_after`` stamped half a period later (as the fallback is, between the steps), and
    without that topic's message of ``drop_step``; the recorder's counts follow."""
    source = golden_dir() / GOLDEN
    counts = json.loads(bag_metadata(source)['custom_data']['quad_ftc_ros.counts'])
    with Reader(source) as reader:
        writer = Writer(target, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        out = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                           rihs01=c.digest,
                                           offered_qos_profiles=c.ext.offered_qos_profiles)
               for c in reader.connections}
        steps: dict[str, int] = {}
        for connection, timestamp, data in reader.messages():
            step = steps.setdefault(connection.topic, 0)
            steps[connection.topic] += 1
            if connection.topic not in FALLBACK:
                writer.write(out[connection.id], timestamp, data)
                continue
            if step != drop_step:
                writer.write(out[connection.id], timestamp, data)
            else:
                counts[connection.topic]['received'] -= 1
                counts[connection.topic]['written'] -= 1
            if step in extra_after:
                msg = TYPES.deserialize_cdr(data, connection.msgtype)
                msg.header.stamp.nanosec += OFF_STEP_NS
                writer.write(out[connection.id], timestamp + OFF_STEP_NS,
                             TYPES.serialize_cdr(msg, connection.msgtype))
                counts[connection.topic]['received'] += 1
                counts[connection.topic]['written'] += 1
        for key, value in bag_metadata(source)['custom_data'].items():
            writer.set_custom_data(key, value)
        writer.set_custom_data('quad_ftc_ros.counts', json.dumps(counts))
        writer.close()
    return target


def check(bag: Path, *, fallback: tuple[str, ...]) -> int:
    scenario = load_scenario(GOLDEN)
    return summarize(bag, scenario, load_model_config(), 1.0,
                     per_step_topics(optional=()), fallback_topics=fallback)


def test_fallback_commands_between_the_steps_are_said_not_counted_as_steps(tmp_path, capsys):
    bag = edited_copy(tmp_path / 'bag', extra_after={3000, 3001, 3002})
    assert check(bag, fallback=FALLBACK) == EXIT_OK
    out = capsys.readouterr().out
    assert ('3 on /quad/control_effort, 3 on /quad/thrust_cmd, 3 on /quad/thrust_applied, 3 on '
            '/quad/fault_state stamped between the steps: the stale-input fallback') in out
    assert 'x IAE' in out


def test_in_lockstep_a_message_between_the_steps_fails_the_run(tmp_path, capsys):
    bag = edited_copy(tmp_path / 'bag', extra_after={3000})
    assert check(bag, fallback=()) == EXIT_FAILED
    assert 'expected 4000 messages per topic, got /quad/control_effort 4001' in \
        capsys.readouterr().err


def test_a_step_without_its_command_fails_even_when_a_fallback_makes_up_the_number(
        tmp_path, capsys):
    bag = edited_copy(tmp_path / 'bag', extra_after={3000}, drop_step=DROPPED_STEP)
    assert check(bag, fallback=FALLBACK) == EXIT_FAILED
    assert 'expected 4000 messages per topic, got /quad/control_effort 3999' in \
        capsys.readouterr().err


def test_fault_figures_judge_each_estimate_on_the_truth_of_its_own_step():
    """A fallback's fault state between the steps is not the truth of any estimate: the
    figures are those of the bag without it; a truth that is off by a step would move them."""
    import dataclasses

    import numpy as np

    from quad_ftc_ros.bags.reader import read_bag
    from quad_ftc_ros.evaluation.fdi import bag_fdi_metrics, FDI_TOPICS, TRUTH_TOPIC

    faults = load_scenario('hover_fault_ekf').faults
    data = read_bag(golden_dir() / 'hover_fault_ekf', topics=list(FDI_TOPICS))
    want = bag_fdi_metrics(data, faults)
    truth = data.topics[TRUTH_TOPIC]
    healthy = np.ones((50, 4))                  # a wrong truth, between the steps
    between = truth.stamp_ns[1000:1050] + OFF_STEP_NS
    data.topics[TRUTH_TOPIC] = dataclasses.replace(
        truth, log_ns=np.concatenate([truth.log_ns, between]),
        stamp_ns=np.concatenate([truth.stamp_ns, between]),
        values={'position': np.concatenate([truth.values['position'], healthy])})
    assert bag_fdi_metrics(data, faults) == want
    late = dataclasses.replace(truth, stamp_ns=truth.stamp_ns + 5_000_000)    # a step off
    data.topics[TRUTH_TOPIC] = late
    assert bag_fdi_metrics(data, faults) != want
