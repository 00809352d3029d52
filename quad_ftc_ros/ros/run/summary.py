"""What a run says when it ends: the bag checked against the step count, its metrics."""

from __future__ import annotations

import dataclasses
from pathlib import Path
import re
import shutil

import numpy as np

from quad_ftc_ros.bags.reader import TopicData
from quad_ftc_ros.bags.recover import needs_recovery, recover_bag
from quad_ftc_ros.core.errors import EXIT_FAILED, EXIT_OK, QuadFtcError
from quad_ftc_ros.core.scenario import Scenario
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.ros.run.processes import run_notice
from quad_ftc_ros.ros.topics import TopicMap

WALL_CLOCK_SANITY_MS = 60_000  # a stamp-to-arrival latency beyond this means sim-time stamps


def recover_if_needed(bag: Path) -> None:
    """Rebuild the bag of a recorder that died before closing it."""
    if needs_recovery(bag):
        try:
            counts = recover_bag(bag)
        except QuadFtcError as exc:
            run_notice(f'bag not recovered: {exc}')
            return
        run_notice(f'node recorder did not close the bag {bag}: recovered '
                   f'{sum(counts.values())} messages written before it died (marked incomplete)')


def keep_run_files(run_dir: Path, bag: Path) -> None:
    """Move the parameters and logs of the run into the bag folder, beside the .mcap; where
    they do not fit (a full disk), leave them where they are and say so."""
    if bag.is_dir():
        target = bag / 'run'
        try:
            shutil.copytree(run_dir, target, dirs_exist_ok=True)
        except OSError as exc:    # shutil.Error (an OSError) lists each file's failure as
            # str(OSError), '[Errno 28] No space left on device: paths': keep the reason
            text = exc.args[0][0][2] if isinstance(exc, shutil.Error) and exc.args[0] else str(exc)
            reason = re.sub(r'^\[Errno \d+\] ([^:]*).*', r'\1', text)
            shutil.rmtree(target, ignore_errors=True)
            run_notice(f'run logs kept in {run_dir} (not copied into {bag}: {reason})')
            return
    shutil.rmtree(run_dir, ignore_errors=True)


def summarize(bag: Path, scenario: Scenario, config: ModelConfig, wall: float,
               topics: list[str], decimated: dict[str, int] | None = None, *,
               fallback_topics: tuple[str, ...] = ()) -> int:
    """Check the bag holds one message per topic per step (and one per N steps on each
    ``decimated`` topic -> N), then print the metrics from it.

    ``fallback_topics`` (on the wall clock: the controller's outputs and what follows from
    them) may hold more: the stale-input fallback, stamped by the wall clock between the
    odometry's steps. Their messages stamped on a step are counted, the others said."""
    from quad_ftc_ros.bags.reader import decoded_messages, message_counts, read_bag
    from quad_ftc_ros.evaluation.fdi import bag_fdi_metrics, FDI_TOPICS
    from quad_ftc_ros.evaluation.metrics import bag_metrics, bag_recoverability, METRIC_TOPICS
    from quad_ftc_ros.evaluation.state_estimation import (
        bag_state_estimation_metrics,
        DIAGNOSTICS_TOPIC,
        STATE_ESTIMATION_TOPICS,
    )
    from quad_ftc_ros.reports.tables import print_metrics

    counts = message_counts(bag)
    fallback = [t for t in fallback_topics if t in topics]
    # Read once: what every figure below uses (the estimators' too), and the topics the
    # fallback may add to. The tracking figures take the steps' messages alone; the fault
    # estimation judges each estimate on the truth as recorded (bag_fdi_metrics).
    wanted = [*METRIC_TOPICS, *fallback,
              *(FDI_TOPICS if scenario.estimator is not None else ()),
              *(STATE_ESTIMATION_TOPICS if scenario.state_estimator is not None else ())]
    recorded_data = read_bag(bag, topics=list(dict.fromkeys(wanted)))
    data = dataclasses.replace(recorded_data, topics=dict(recorded_data.topics))
    recorded = data.recorded_counts() or {}
    steps = data[METRIC_TOPICS[0]].stamp_ns
    off_step = {t: int(np.sum(~np.isin(data.topics[t].stamp_ns, steps)))
                for t in fallback if t in data.topics}
    counts = {t: n - off_step.get(t, 0) for t, n in counts.items()}
    for topic in off_step:                  # the per-step figures: the steps' messages alone
        data.topics[topic] = on_steps(data.topics[topic], steps)
    wrong = {t: counts.get(t, 0) for t in topics if counts.get(t, 0) != scenario.steps}
    if wrong:
        run_notice(f'bag {bag}: expected {scenario.steps} messages per topic, got '
                   + ', '.join(f'{t} {n}' for t, n in wrong.items()))
        return EXIT_FAILED
    sparse = {t: -(-scenario.steps // every) for t, every in (decimated or {}).items() if every}
    short = {t: counts.get(t, 0) for t, n in sparse.items() if counts.get(t, 0) != n}
    if short:
        run_notice(f'bag {bag}: expected ' + ', '.join(f'{sparse[t]} messages on {t}, got {n}'
                                                    for t, n in short.items()))
        return EXIT_FAILED
    lost = {t: c for t, c in recorded.items() if t in topics
            and not c['received'] == c['written'] == scenario.steps + off_step.get(t, 0)}
    if lost or not recorded:
        run_notice(f'bag {bag}: node recorder received/wrote '
                   + (', '.join(f'{t} {c["received"]}/{c["written"]}'
                                for t, c in lost.items()) or 'nothing it reported')
                   + f', expected {scenario.steps} each')
        return EXIT_FAILED
    print_metrics(f'{scenario.name}: {scenario.duration:g} s simulated in {wall:.1f} s wall '
                  f'(real-time factor {scenario.duration / wall:.1f}), from the bag',
                  bag_metrics(data, config))
    label = bag_recoverability(data)
    if label is not None:
        print(label.line())
    if scenario.estimator is not None:
        estimation = bag_fdi_metrics(recorded_data, scenario.faults)
        if estimation is not None:
            print_metrics(f'fault estimation ({scenario.estimator.name}), from the bag',
                          estimation)
    if scenario.suite.enabled and not sensors_complete(bag, counts):
        return EXIT_FAILED
    if scenario.state_estimator is not None:
        state_estimation = bag_state_estimation_metrics(
            recorded_data, scenario.period_ns / 1e9, decoded_messages(bag, DIAGNOSTICS_TOPIC))
        if state_estimation is not None:
            print_metrics(f'state estimation ({scenario.state_estimator.name}), from the bag',
                          state_estimation)
    if any(off_step.values()):
        print(', '.join(f'{n} on {t}' for t, n in off_step.items() if n)
              + ' stamped between the steps: the stale-input fallback (the controller\'s log '
              'says when)')
    print(f'bag: {bag} ({sum(counts.values()) + sum(off_step.values())} messages: '
          f'{scenario.steps} on each of the {len(topics)} per-step topics'
          + ''.join(f', {n} on {t}' for t, n in sparse.items()) + ')')
    return EXIT_OK


def on_steps(topic: TopicData, steps: np.ndarray) -> TopicData:
    """The messages of ``topic`` stamped on one of ``steps``."""
    keep = np.isin(topic.stamp_ns, steps)
    return dataclasses.replace(topic, log_ns=topic.log_ns[keep], stamp_ns=topic.stamp_ns[keep],
                               values={k: v[keep] for k, v in topic.values.items()})


def sensors_complete(bag: Path, counts: dict[str, int]) -> bool:
    """Whether the bag holds every sample the plant announced (/quad/sensors_sent); says
    which topic lost how many when not."""
    from quad_ftc_ros.ros.graph import SAMPLE_ROLES
    from quad_ftc_ros.ros.run.replay import sample_counts
    from quad_ftc_ros.ros.topics import DEFAULT_TOPICS

    per_step = sample_counts(bag, [DEFAULT_TOPICS.name(role) for role in SAMPLE_ROLES])
    announced = {t: sum(steps) for t, steps in per_step.items()}
    short = {t: n for t, n in announced.items() if counts.get(t, 0) != n}
    if short:
        run_notice(f'bag {bag}: the plant announced ' + ', '.join(
            f'{n} messages on {t}, the bag has {counts.get(t, 0)}' for t, n in short.items()))
    return not short


def summarize_wall(bag: Path, topic_map: TopicMap, source_role: str = 'state_in') -> int:
    """Without a plant: what arrived, how regularly, and how old each command's state was
    (``source_role``: the source's role, the state or a rig's IMU)."""
    import numpy as np

    from quad_ftc_ros.bags.reader import read_bag

    data = read_bag(bag)
    source, commands = data[topic_map.name(source_role)], data[topic_map.name('thrust_cmd')]
    print(f'bag: {bag} ({sum(data.counts().values())} messages)')
    for topic, count in data.counts().items():
        print(f'  {topic:<24} {count}')
    if len(source) < 2:
        run_notice(f'bag {bag}: {len(source)} messages arrived on {topic_map.name(source_role)}')
        return EXIT_FAILED
    if len(commands) == 0:
        run_notice(f'bag {bag}: {len(source)} messages arrived on {topic_map.name(source_role)}'
                   f' but no command on {topic_map.name("thrust_cmd")}')
        return EXIT_FAILED
    gaps = np.diff(source.log_ns) / 1e6
    print(f'source {topic_map.name(source_role)}: {1e3 / gaps.mean():.1f} Hz, inter-arrival '
          f'jitter (std) {gaps.std():.3f} ms, largest gap {gaps.max():.1f} ms')
    answered = np.isin(commands.stamp_ns, source.stamp_ns)
    latency = (commands.log_ns[answered] - commands.stamp_ns[answered]) / 1e6
    if np.median(np.abs(latency)) > WALL_CLOCK_SANITY_MS:
        print(f'{int(answered.sum())} commands answered states whose stamps are not wall-clock '
              'time (a played bag?): no latency to measure')
    else:
        print(f'state stamp -> command at the recorder: median {np.median(latency):.2f} ms, '
              f'p99 {np.percentile(latency, 99):.2f} ms ({int(answered.sum())} commands)')
    return EXIT_OK
