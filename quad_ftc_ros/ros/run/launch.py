"""``quad-ftc run``: start the graph as separate processes on a private domain and record it."""

from __future__ import annotations

import datetime
from pathlib import Path
import signal
import subprocess
import tempfile
import time

from quad_ftc_ros.bags.folder import check_bag_folder, estimate_bag_bytes
from quad_ftc_ros.bags.reader import bag_failures
from quad_ftc_ros.core.closed_loop import check_memory
from quad_ftc_ros.core.controllers.host import preflight
from quad_ftc_ros.core.errors import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, QuadFtcError
from quad_ftc_ros.core.estimators.host import EstimatorHost
from quad_ftc_ros.core.scenario import load_scenario, Scenario
from quad_ftc_ros.core.state_estimators.host import StateEstimatorHost
from quad_ftc_ros.core.vehicle import ModelConfig
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.nodes.live import check_port as check_live_port
from quad_ftc_ros.ros.nodes.live import HOST as LIVE_HOST
from quad_ftc_ros.ros.run.domains import DomainLease, FixedDomain, ros_environment
from quad_ftc_ros.ros.run.params_files import (
    DEFAULT_STEP_TIMEOUT,
    MARKERS_EVERY,
    node_parameters,
    nodes_of_run,
    optional_roles,
    scenario_nodes,
    source_roles,
    write_params_file,
)
from quad_ftc_ros.ros.run.processes import (
    cleanup_notice,
    COMPOSED,
    killed_notice,
    ProcessGroup,
    run_notice,
    supervise,
)
from quad_ftc_ros.ros.run.ready import watch
from quad_ftc_ros.ros.run.shm import clean_zombie_segments
from quad_ftc_ros.ros.run.summary import (
    keep_run_files,
    recover_if_needed,
    summarize,
    summarize_wall,
)
from quad_ftc_ros.ros.topics import DEFAULT_MAP, load_topic_map, per_step_topics, resolve_topic_map


class Interrupted(Exception):
    """SIGINT or SIGTERM reached the entry script."""

SUMMARY_BYTES_PER_STEP = 8 * (12 + 6 + 4) + 3 * 16    # metric topics' values, stamps


def suite_rates(scenario: Scenario) -> dict[str, float]:
    """Messages per control step on the sensor suite's topics."""
    suite, rate = scenario.suite, scenario.control_rate
    return {**({} if suite.imu is None else {'imu': suite.imu.rate / rate}),
            **({} if suite.mocap is None else {'mocap': suite.mocap.rate / rate})}


def default_bag_path(scenario: Scenario) -> Path:
    """bags/<scenario>-<timestamp>/ under the working directory."""
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    return Path('bags') / f'{scenario.name}-{stamp}'


def check_for_strangers(domain: int, topic_map, *, no_plant: bool,
                        sources: tuple[str, ...] = ('state_in',)) -> None:
    """On a domain the user chose: refuse (one line) when another node publishes one of the
    run's topics or has one of its node names; without a plant, warn instead (the source's
    publisher on the state topic is expected, and so is anyone's reference)."""
    from quad_ftc_ros.ros.run.strangers import find_strangers

    with tempfile.TemporaryDirectory(prefix='quad-ftc-probe-') as logs:
        found = find_strangers(
            ros_environment(domain, Path(logs)),
            [topic_map.name(role) for role in graph.ROLE_TYPES],
            nodes_of_run(no_plant=no_plant, estimated=True, state_estimated=True),
            expected_publishers=[topic_map.name('reference'), topic_map.name('diagnostics')]
            + ([topic_map.name(role) for role in sources] if no_plant else []))
    if not found:
        return
    if no_plant:
        for sentence in found:
            run_notice(f'warning: --domain {domain}: {sentence}')
        return
    more = f' (and {len(found) - 1} more)' if len(found) > 1 else ''
    raise QuadFtcError(f'--domain {domain}: {found[0]}{more}; their messages would mix with '
                       "the run's: stop them or choose another --domain")


def run_graph(scenario_name: str, *, bag: Path | None = None, realtime: bool = False,
              plot: bool = False, config: ModelConfig | None = None,
              compression: str = 'none', step_timeout: float = DEFAULT_STEP_TIMEOUT,
              topics: str = DEFAULT_MAP, no_plant: bool = False,
              domain: int | None = None, composed: bool = False,
              controller: str | None = None, estimator: str | None = None,
              state_estimator: str | None = None, markers_every: int = MARKERS_EVERY,
              live: int | None = None) -> int:
    """Run a scenario through the ROS 2 graph; return the exit status (0, 1, 2 or 130).

    ``no_plant`` (wall clock only) leaves the state to an outside source on the map's
    ``state_in`` topic and records for the scenario's duration from its first message.
    ``composed`` hosts every node in one process on one executor instead of one each.
    ``controller``, ``estimator`` and ``state_estimator`` name a law and estimators that
    replace the scenario's (core.scenario.load_scenario); the plant publishes its markers
    every ``markers_every``-th step (0: never). ``live``: a port of 127.0.0.1 on which the
    recorder serves the run's topics to Foxglove while it records them (nodes.live).
    """
    scenario = load_scenario(scenario_name, controller=controller, estimator=estimator,
                             state_estimator=state_estimator)
    # what the summary reads back from the bag: the state, efforts and thrusts, with stamps
    check_memory(scenario, bytes_per_step=SUMMARY_BYTES_PER_STEP, what="summary's arrays")
    config = scenario.model_config() if config is None else config
    if not step_timeout > 0.0:
        raise QuadFtcError(f'--step-timeout {step_timeout}: must be > 0 s')
    if markers_every < 0:
        raise QuadFtcError(f'--markers-every {markers_every}: must be >= 0 (0: no markers)')
    if live is not None:
        check_live_port(live)
    if no_plant and not realtime:
        raise QuadFtcError('--no-plant needs --realtime: without the plant nothing steps the '
                           'lockstep clock')
    topic_map_path = resolve_topic_map(topics).resolve()
    topic_map = load_topic_map(str(topic_map_path))
    bag = default_bag_path(scenario) if bag is None else Path(bag)
    check_bag_folder(bag, estimate_bag_bytes(
        scenario.steps, graph.per_step_roles(realtime=realtime, optional=optional_roles(scenario)),
        {} if no_plant else {role: markers_every for role in graph.node(graph.PLANT)
                             .decimated_outputs}, compression, suite_rates(scenario)))
    host = preflight(scenario.controller, config.vehicle, control_rate=scenario.control_rate,
                     state=scenario.initial_state, reference=scenario.reference)
    if scenario.estimator is not None:     # one that cannot be built is refused here
        EstimatorHost(scenario.estimator, config.vehicle, control_rate=scenario.control_rate,
                      delays=scenario.delays)
    if scenario.state_estimator is not None:
        StateEstimatorHost(scenario.state_estimator, config.vehicle,
                           control_rate=scenario.control_rate,
                           initial_state=scenario.initial_state)
    if domain is not None:
        check_for_strangers(FixedDomain(domain).domain, topic_map, no_plant=no_plant,
                            sources=source_roles(scenario))
    run_dir = Path(tempfile.mkdtemp(prefix=f'quad-ftc-{scenario.name}-'))
    params_file = run_dir / 'params.yaml'
    write_params_file(params_file, node_parameters(
        scenario, config, bag.resolve(), realtime=realtime, compression=compression,
        step_timeout=step_timeout, topic_map=str(topic_map_path), no_plant=no_plant,
        active_law=host.active, markers_every=markers_every, live_port=live or 0))
    lease = DomainLease() if domain is None else FixedDomain(domain)
    nodes = scenario_nodes(scenario, no_plant=no_plant)
    group = ProcessGroup(params_file, run_dir, ros_environment(lease.domain, run_dir / 'ros_log'),
                         nodes, composed=composed)
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def interrupt(signum, frame):
        raise Interrupted()

    for signum in previous:
        signal.signal(signum, interrupt)
    status = EXIT_OK
    wall_start = time.monotonic()
    mode = f'{scenario.controller.name}, '
    mode += 'lockstep' if not realtime else 'real time, no plant' if no_plant else 'real time'
    mode += ', composed (one process)' if composed else ''
    print(f'{scenario.name}: {scenario.steps} steps at {scenario.control_rate:g} Hz, {mode}, '
          f'ROS_DOMAIN_ID={lease.domain}', flush=True)
    if no_plant:
        print(f'waiting for {topic_map.name(source_roles(scenario)[0])}; recording '
              f'{scenario.duration:g} s from its first message', flush=True)
    if live is not None:
        print(f'live view: ws://{LIVE_HOST}:{live} (Foxglove: Open connection; layout '
              'msg_configs/foxglove_layout.json)', flush=True)
    deferred: QuadFtcError | None = None
    summarized = False
    watcher = None
    try:
        group.start()
        if no_plant:       # says when the source may start (ready.READY)
            counts = graph.subscriber_counts(nodes, active=host.active,
                                             estimated=scenario.estimator is not None,
                                             state_estimated=scenario.state_estimator is not None)
            watcher = watch(ros_environment(lease.domain, run_dir / 'ros_log'),
                            {topic_map.name(role): count for role, count in counts.items()
                             if count})
        finishers = ((COMPOSED,) if composed else
                     tuple(name for name in nodes if graph.node(name).finishes))
        status = supervise(group, finishers, stop_others=not realtime)
        wall = time.monotonic() - wall_start
        if status == EXIT_OK:      # the bag is closed: check it while the other nodes stop
            summarized = True
            try:
                status = (summarize_wall(bag, topic_map, source_roles(scenario)[0])
                          if no_plant else summarize(
                    bag, scenario, config, wall,
                    per_step_topics(realtime, topic_map, optional_roles(scenario)),
                    {topic_map.name('markers'): markers_every},
                    fallback_topics=tuple(topic_map.name(role) for role in graph.FALLBACK_ROLES)
                    if realtime else ()))
                failures = bag_failures(bag)
                for failure in failures:
                    run_notice(failure)
                if failures:
                    status = EXIT_FAILED
            except QuadFtcError as exc:     # reported once everything is cleaned up
                deferred = exc
    except Interrupted:
        run_notice('interrupted: stopping the graph and closing the bag')
        status = EXIT_INTERRUPTED
    finally:
        try:
            if watcher is not None and watcher.poll() is None:
                watcher.send_signal(signal.SIGINT)    # (it closes its DDS participant)
                try:
                    watcher.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    watcher.kill()
                    watcher.wait()
            group.stop()
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            lease.release()
    recover_if_needed(bag)
    removed = clean_zombie_segments()
    if removed:
        run_notice(cleanup_notice(len(removed), group.killed))
    elif group.killed:
        run_notice(killed_notice(group.killed))
    keep_run_files(run_dir, bag)
    if deferred is not None:
        raise deferred
    if not summarized and (bag / 'metadata.yaml').is_file():
        print(f'bag (partial): {bag}')
    if status == EXIT_OK and plot:
        from quad_ftc_ros.reports.figures import plot_bags

        for path in plot_bags([bag], bag / 'figures'):
            print(f'figure: {path}')
    return status


