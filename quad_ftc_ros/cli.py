"""The ``quad-ftc`` entry script: simulate in process, run the ROS graph, inspect bags."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import re
import sys
import tempfile
import time
from typing import Sequence

from quad_ftc_ros.bags.diff import DEFAULT_TOLERANCE
from quad_ftc_ros.campaigns.sweeps import ENVELOPE_STEP
from quad_ftc_ros.core.errors import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    QuadFtcError,
)
from quad_ftc_ros.ros import graph
from quad_ftc_ros.ros.nodes.live import DEFAULT_PORT as LIVE_PORT
from quad_ftc_ros.ros.run.params_files import DEFAULT_STEP_TIMEOUT, MARKERS_EVERY
from quad_ftc_ros.ros.topics import DEFAULT_MAP

RESULTS_DIR = Path('docs') / 'results'      # the page's numbers, one JSON file per section
PAGE = Path('docs') / 'REPRODUCTION.md'

FIG4_PAIR = ['paper_fig4_ftsmc', 'paper_fig4_dsf']


def _check_writable(path: Path) -> None:
    """Refuse, before a run, an output file its folder will not take: a file written there
    and removed (permissions alone do not tell: root ignores them, a read-only mount not)."""
    try:
        handle, probe = tempfile.mkstemp(dir=path.parent, prefix='.quad-ftc-', suffix='.probe')
        os.close(handle)
        os.unlink(probe)
    except OSError as exc:
        raise QuadFtcError(f'--out {path}: cannot write into {path.parent} '
                           f'({exc.strerror})') from None


def cmd_sim(args: argparse.Namespace) -> int:
    """Run a scenario in process, without ROS."""
    from quad_ftc_ros.core.closed_loop import check_memory, simulate
    from quad_ftc_ros.core.controllers.host import preflight
    from quad_ftc_ros.core.scenario import load_scenario
    from quad_ftc_ros.core.vehicle import DEFAULT_VEHICLE
    from quad_ftc_ros.evaluation.fdi import result_fdi_metrics
    from quad_ftc_ros.evaluation.metrics import result_metrics
    from quad_ftc_ros.evaluation.state_estimation import result_state_estimation_metrics
    from quad_ftc_ros.reports.tables import print_metrics

    scenario = load_scenario(args.scenario, controller=args.controller,
                             estimator=args.estimator, state_estimator=args.state_estimator)
    if args.out is not None and args.out.suffix != '.npz':
        raise QuadFtcError(f'--out {args.out}: expected a .npz file name')
    if args.out is not None and (args.out.is_dir() or not args.out.parent.is_dir()):
        raise QuadFtcError(f'--out {args.out}: ' + ('is a folder' if args.out.is_dir() else
                                                     f'no folder {args.out.parent}'))
    if args.out is not None:
        _check_writable(args.out)
    check_memory(scenario)
    config = scenario.model_config()
    vehicle_name = config.vehicle.name
    # as quad-ftc run does: a law that fails at its first step is refused before the run
    preflight(scenario.controller, config.vehicle, control_rate=scenario.control_rate,
              state=scenario.initial_state, reference=scenario.reference)
    result = simulate(scenario, config)
    print_metrics(f'{scenario.name}: {scenario.steps} steps, {scenario.duration:g} s simulated '
                  f'(in process, {scenario.controller.name}'
                  + ('' if scenario.vehicle == DEFAULT_VEHICLE else f', vehicle {vehicle_name}')
                  + ')', result_metrics(result))
    print(scenario.recoverability(config.vehicle).line())
    if args.out is not None:
        try:
            result.save(args.out)
        except OSError as exc:
            raise QuadFtcError(f'--out {args.out}: cannot write it ({exc.strerror})') from None
        print(f'arrays written to {args.out}')
    estimation = result_fdi_metrics(result)
    if estimation is not None:
        print_metrics(f'fault estimation ({scenario.estimator.name})', estimation)
    state_estimation = result_state_estimation_metrics(result)
    if state_estimation is not None:
        print_metrics(f'state estimation ({scenario.state_estimator.name})', state_estimation)
    for failure in result.failures:
        print(f'quad-ftc sim: {failure}', file=sys.stderr)
    return EXIT_FAILED if result.failures else EXIT_OK


def cmd_run(args: argparse.Namespace) -> int:
    """Run a scenario through the ROS 2 graph and record it."""
    from quad_ftc_ros.ros.run.launch import run_graph

    return run_graph(args.scenario, bag=args.bag, realtime=args.realtime, plot=args.plot,
                     compression=args.compression, step_timeout=args.step_timeout,
                     topics=args.topics, no_plant=args.no_plant, domain=args.domain,
                     composed=args.composed, controller=args.controller,
                     estimator=args.estimator, state_estimator=args.state_estimator,
                     markers_every=args.markers_every, live=args.live)


def cmd_info(args: argparse.Namespace) -> int:
    """Describe a bag like ``ros2 bag info``."""
    from quad_ftc_ros.bags.reader import describe
    from quad_ftc_ros.bags.recover import recovery_advice, unclosed_reason

    folder = args.bag.parent if args.bag.suffix == '.mcap' else args.bag
    reason = unclosed_reason(folder)
    if reason is not None:
        print(f'Bag:          {folder}\nComplete:     no: the recorder did not close it '
              f'({reason}); {recovery_advice(args.bag)}')
        return EXIT_FAILED
    print(describe(args.bag))
    return EXIT_OK


def cmd_play(args: argparse.Namespace) -> int:
    """Publish a bag's messages with their recorded spacing."""
    import os

    from quad_ftc_ros.ros.run.play import play_bag

    if args.domain is not None:
        os.environ['ROS_DOMAIN_ID'] = str(args.domain)
    count = play_bag(args.bag, rate=args.rate, topics=args.topics or None, wait=args.wait)
    print(f'played {count} messages from {args.bag}')
    return EXIT_OK


def cmd_recover(args: argparse.Namespace) -> int:
    """Rebuild a bag whose recorder died before closing it."""
    from quad_ftc_ros.bags.recover import needs_recovery, recover_bag

    if not args.bag.exists():
        raise QuadFtcError(f'{args.bag}: no such bag folder or .mcap file')
    if not needs_recovery(args.bag):
        raise QuadFtcError(f'{args.bag}: nothing to recover (its .mcap is complete, or there is '
                           'none)')
    counts = recover_bag(args.bag)
    folder = args.bag.parent if args.bag.suffix == '.mcap' else args.bag
    print(f'recovered {sum(counts.values())} messages into {folder} (marked incomplete): '
          + ', '.join(f'{topic} {count}' for topic, count in counts.items()))
    return EXIT_OK


def cmd_import(args: argparse.Namespace) -> int:
    """A PX4 flight log (ULog) as a bag of the graph's topics."""
    from quad_ftc_ros.bags.flight_log import import_log
    from quad_ftc_ros.core.vehicle import load_model_config

    vehicle = load_model_config(args.vehicle).vehicle
    counts = import_log(args.log, vehicle, args.bag)
    print(f'imported {args.log} ({vehicle.name}) into {args.bag}: '
          + ', '.join(f'{topic} {count}' for topic, count in counts.items()))
    return EXIT_OK


def cmd_fdi(args: argparse.Namespace) -> int:
    """A fault estimator over a bag's odometry and commands, in process, scored against the
    bag's fault label when it has one."""
    import json
    import time

    from quad_ftc_ros.bags.reader import bag_folder, read_bag
    from quad_ftc_ros.core.estimators.registry import parse_estimator
    from quad_ftc_ros.core.vehicle import load_model_config
    from quad_ftc_ros.evaluation import flight_fdi
    from quad_ftc_ros.reports.tables import print_metrics

    if args.bag_out is not None and args.bag_out.exists():
        raise QuadFtcError(f'--bag {args.bag_out}: already exists (give a new folder)')
    spec = parse_estimator(args.estimator, '--estimator')
    if not spec.runs:
        raise QuadFtcError(f'--estimator {spec.name}: the oracle estimates nothing; give an '
                           'estimator (mm, ekf or a plug-in)')
    bag = read_bag(bag_folder(args.bag), [flight_fdi.ODOMETRY, flight_fdi.COMMANDS,
                                          flight_fdi.LABEL])
    record = json.loads(bag.custom_data.get(flight_fdi.RECORD_KEY, '{}'))
    vehicle_name = args.vehicle or record.get('vehicle')
    if vehicle_name is None:
        raise QuadFtcError(f'{args.bag}: its record names no vehicle (a bag of quad-ftc '
                           'import does): give --vehicle')
    vehicle = load_model_config(vehicle_name).vehicle
    inputs = flight_fdi.grid_inputs(bag, args.rate)
    began = time.perf_counter()
    estimates = flight_fdi.run_estimator(inputs, spec, vehicle)
    took = time.perf_counter() - began
    print(f'{spec.name} on {args.bag} ({vehicle.name}): {len(inputs.stamps)} steps at '
          f'{inputs.rate:g} Hz (the odometry at {inputs.source_rate:.1f} Hz, interpolated), '
          f'{took:.2f} s')
    label = flight_fdi.bag_label(bag)
    if label is None:
        print(f'no fault label ({flight_fdi.LABEL}): estimates not scored')
    else:
        print_metrics(f'against the label ({flight_fdi.LABEL})',
                      flight_fdi.score(estimates, label))
    if args.bag_out is not None:
        from quad_ftc_ros.ros.run.fdi import fdi_scenario, write_estimates

        counts = write_estimates(
            args.bag_out, estimates, inputs,
            {'bag': str(args.bag), 'estimator': spec.name, 'vehicle': vehicle_name,
             'rate': inputs.rate},
            fdi_scenario(args.bag_out.name, vehicle_name, spec.name, inputs))
        print(f'estimates written to {args.bag_out}: '
              + ', '.join(f'{topic} {count}' for topic, count in counts.items()))
    if estimates.failure is not None:
        print(f'quad-ftc fdi: {estimates.failure}', file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def cmd_identify(args: argparse.Namespace) -> int:
    """What a flight log's healthy hover tells of its vehicle; a vehicle file of it."""
    from quad_ftc_ros.core.params import load_yaml, resolve_config_file
    from quad_ftc_ros.core.vehicle import load_model_config
    from quad_ftc_ros.evaluation.identify import identify, vehicle_file
    from quad_ftc_ros.reports.tables import print_metrics

    if args.out is not None and args.out.exists():
        raise QuadFtcError(f'--out {args.out}: already exists (give a new file)')
    vehicle = load_model_config(args.vehicle).vehicle
    ident = identify(args.log, vehicle)
    print_metrics(f'{args.log.name}: {vehicle.name} identified from its hover', ident)
    if args.out is not None:
        source = load_yaml(resolve_config_file(args.vehicle, 'vehicles', 'vehicle'))
        args.out.write_text(vehicle_file(ident, source))
        load_model_config(str(args.out))            # what was written reads back
        print(f'vehicle file written to {args.out}')
    return EXIT_OK


def cmd_plot(args: argparse.Namespace) -> int:
    """Figures of one or more bags, or of a campaign's results folder."""
    from quad_ftc_ros.campaigns import engine

    campaigns = [path for path in args.bags if (path / engine.IDENTITY).is_file()]
    for folder in campaigns:
        from quad_ftc_ros.campaigns.spec import load_campaign
        from quad_ftc_ros.reports.campaign_figures import plot_campaign

        campaign = load_campaign(engine.campaign_source(folder))
        for path in plot_campaign(campaign, engine.read_results(folder), folder / 'figures'):
            print(f'figure: {path}')
    bags = [path for path in args.bags if path not in campaigns]
    if bags:
        from quad_ftc_ros.reports.figures import plot_bags

        for path in plot_bags(bags, args.out):
            print(f'figure: {path}')
    return EXIT_OK


def cmd_compare(args: argparse.Namespace) -> int:
    """Metrics of several bags side by side, or of control laws on the same scenarios."""
    modes = [option for option, given in (('bags', args.bags), ('--laws', args.laws),
                                          ('--estimators', args.estimators),
                                          ('--state-estimators', args.state_estimators))
             if given]
    if len(modes) > 1:
        raise QuadFtcError(f'compare: {" and ".join(modes)}: give one of them')
    if args.plot is not None and not (args.estimators or args.state_estimators):
        raise QuadFtcError('compare: --plot is for --estimators or --state-estimators')
    if args.laws:
        return _compare_laws(args)
    if args.estimators or args.state_estimators:
        return _compare_estimators(args)
    if args.scenarios is not None:
        raise QuadFtcError('compare: --scenarios is for --laws, --estimators or '
                           '--state-estimators')
    if not args.bags:
        raise QuadFtcError('compare: give bags, or --laws, --estimators or --state-estimators')
    from quad_ftc_ros.bags.reader import decoded_messages, read_bag
    from quad_ftc_ros.core.scenario import DEFAULT_RATE
    from quad_ftc_ros.core.vehicle import load_model_config
    from quad_ftc_ros.evaluation.fdi import bag_fdi_metrics, ESTIMATE_TOPIC
    from quad_ftc_ros.evaluation.metrics import bag_faults, bag_metrics, bag_record
    from quad_ftc_ros.evaluation.state_estimation import (
        bag_state_estimation_metrics,
        DIAGNOSTICS_TOPIC,
    )
    from quad_ftc_ros.reports.figures import bag_label
    from quad_ftc_ros.reports.tables import metrics_side_by_side

    config = load_model_config()
    bags = [read_bag(path) for path in args.bags]
    labels = [bag_label(bag) for bag in bags]
    print(metrics_side_by_side(labels, [bag_metrics(bag, config) for bag in bags]))
    # the estimators' figures, of the bags that recorded an estimate
    fdi = {label: bag_fdi_metrics(bag, bag_faults(bag)) for label, bag in zip(labels, bags)
           if ESTIMATE_TOPIC in bag.topics}
    fdi = {label: metrics for label, metrics in fdi.items() if metrics is not None}
    if fdi:
        print('\nfault estimation')
        print(metrics_side_by_side(list(fdi), list(fdi.values())))
    state = {label: bag_state_estimation_metrics(
        bag, 1.0 / float((bag_record(bag, 'scenario') or {}).get('control_rate', DEFAULT_RATE)),
        decoded_messages(path, DIAGNOSTICS_TOPIC))
        for label, bag, path in zip(labels, bags, args.bags) if '/quad/odom_est' in bag.topics}
    state = {label: metrics for label, metrics in state.items() if metrics is not None}
    if state:
        print('\nstate estimation')
        print(metrics_side_by_side(list(state), list(state.values())))
    for bag in bags:           # a run whose law failed flew the fallback: its figures say so
        for failure in bag.failures:
            print(f'{bag_label(bag)}: {failure}')
    return EXIT_OK


def _compare_laws(args: argparse.Namespace) -> int:
    """The scenarios flown by each law (in process), and each law's fault envelope."""
    from quad_ftc_ros.campaigns import laws
    from quad_ftc_ros.campaigns.sweeps import physical_bound
    from quad_ftc_ros.core.vehicle import load_model_config
    from quad_ftc_ros.reports.tables import (
        COMPARISON_HEADER,
        comparison_rows,
        ENVELOPE_HEADER,
        envelope_rows,
        render_table,
    )

    runs = laws.fly_laws(args.laws, args.scenarios or laws.SCENARIOS)
    print(render_table(COMPARISON_HEADER, comparison_rows(runs)))
    failed = [(run, failure) for run in runs for failure in run.result.failures]
    if args.envelope:
        config = load_model_config()
        envelopes = laws.envelopes_by_law(args.laws, config=config)
        print(f'\nfault envelope on {laws.ENVELOPE_SCENARIO}: smallest tracking k')
        print(render_table(['law', *ENVELOPE_HEADER],
                           envelope_rows(envelopes, physical_bound(config))))
    for run, failure in failed:
        print(f'quad-ftc compare: {run.scenario}: {failure}', file=sys.stderr)
    return EXIT_FAILED if failed else EXIT_OK


def _compare_estimators(args: argparse.Namespace) -> int:
    """The scenarios flown with each fault or state estimator (in process), and their costs."""
    from quad_ftc_ros.campaigns import estimators
    from quad_ftc_ros.reports import tables

    if args.estimators:
        comparison = estimators.compare_fault_estimators(
            args.estimators, args.scenarios or estimators.FAULT_SCENARIOS)
        print(tables.render_table(tables.FAULT_ESTIMATOR_HEADER,
                                  tables.fault_estimator_rows(comparison.runs)))
        baseline = f'the baseline: the same flights with `{estimators.ORACLE}`'
    else:
        comparison = estimators.compare_state_estimators(
            args.state_estimators, args.scenarios or estimators.STATE_SCENARIOS)
        print(tables.render_table(tables.STATE_ESTIMATOR_HEADER,
                                  tables.state_estimator_rows(comparison.runs)))
        baseline = 'the baseline: the same flights on the true state'
    print(f'\ncost, each estimator\'s flights one after another in this process ({baseline})')
    print(tables.render_table(tables.COST_HEADER, tables.cost_rows(comparison.costs)))
    if args.plot is not None:
        from quad_ftc_ros.reports.figures import figure_fault_estimates, figure_state_errors

        args.plot.mkdir(parents=True, exist_ok=True)
        draw = figure_fault_estimates if args.estimators else figure_state_errors
        for scenario in dict.fromkeys(run.scenario for run in comparison.runs):
            path = args.plot / f'compare_estimators_{scenario}.png'
            draw([run for run in comparison.runs if run.scenario == scenario], path)
            print(f'figure: {path}')
    failed = [(run, failure) for run in comparison.runs for failure in run.failures]
    for run, failure in failed:
        print(f'quad-ftc compare: {run.scenario} with {run.estimator}: {failure}',
              file=sys.stderr)
    return EXIT_FAILED if failed else EXIT_OK


def cmd_regress(args: argparse.Namespace) -> int:
    """Rerun golden scenarios through the graph and compare with their golden bags."""
    from quad_ftc_ros.ros.run.golden import compare_with_golden, verdict

    directory = args.golden or _golden_dir()
    failed = False
    for scenario in args.scenarios or _golden_names(directory):
        golden = directory / scenario
        if not (golden / 'metadata.yaml').is_file():
            raise QuadFtcError(f'{golden}: no golden bag (record one with quad-ftc bless)')
        reports = compare_with_golden(scenario, golden, tolerance=args.tolerance,
                                      composed=args.composed)
        line = verdict(scenario, reports)
        failed |= line.startswith('FAIL')
        print(line, flush=True)
    return EXIT_FAILED if failed else EXIT_OK


def cmd_bless(args: argparse.Namespace) -> int:
    """Re-record golden bags on purpose."""
    from quad_ftc_ros.ros.run.golden import bless, GOLDEN_SCENARIOS

    bless(args.scenarios or GOLDEN_SCENARIOS, args.golden or _golden_dir())
    return EXIT_OK


def cmd_replay(args: argparse.Namespace) -> int:
    """Replay a bag's inputs into one real node and compare its outputs."""
    from quad_ftc_ros.bags.diff import first_divergence
    from quad_ftc_ros.ros.run.replay import replay_node

    reports, failures = replay_node(args.bag, args.node, None,
                                    against=args.against, tolerance=args.tolerance)
    divergence = first_divergence(reports)
    against = args.against or args.bag
    for failure in failures:
        print(f'FAIL {args.node}: during the replay {failure}')
    if failures:
        return EXIT_FAILED
    if divergence is None:
        worst = max(r.max_abs_diff for r in reports)
        print(f'PASS {args.node}: {", ".join(r.topic for r in reports)} match {against} '
              f'(max abs diff {worst:.3g})')
        return EXIT_OK
    print(f'FAIL {args.node}: first divergence from {against}: {divergence}')
    return EXIT_FAILED


def _golden_dir() -> Path:
    from quad_ftc_ros.ros.run.golden import golden_dir

    return golden_dir()


def _golden_names(directory: Path) -> list[str]:
    return sorted(p.parent.name for p in directory.glob('*/metadata.yaml'))


def cmd_sweep_delays(args: argparse.Namespace) -> int:
    """The Table I search: one state's delay at a time, the others at the scenario's."""
    from quad_ftc_ros.campaigns.sweeps import delay_search
    from quad_ftc_ros.core.model import STATE_NAMES
    from quad_ftc_ros.core.scenario import load_scenario
    from quad_ftc_ros.reports.figures import figure_delay_search
    from quad_ftc_ros.reports.tables import DELAY_SEARCH_HEADER, delay_search_rows, render_table

    unknown = [s for s in args.states if s not in STATE_NAMES]
    if unknown:
        raise QuadFtcError(f'--states {unknown[0]}: not a state ({", ".join(STATE_NAMES)})')
    curves = delay_search(load_scenario(args.scenario), states=args.states or STATE_NAMES)
    print(render_table(DELAY_SEARCH_HEADER, delay_search_rows(curves)))
    args.out.mkdir(parents=True, exist_ok=True)
    print(f'figure: {figure_delay_search(curves, args.out / "delay_search.png")}')
    return EXIT_OK


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Measure the page's numbers from fresh bags and sweeps, save them, render the page."""
    from quad_ftc_ros.reports.reproduction import render
    from quad_ftc_ros.ros.run.reproduce import reproduce

    _writable_page(args.out)
    written = reproduce(args.results, args.bags, reuse=args.reuse)
    print(f'numbers: {", ".join(str(p) for p in written)}')
    print(f'written {render(args.results, args.out)}')
    return EXIT_OK


def cmd_report(args: argparse.Namespace) -> int:
    """Render the page and its figures from the saved numbers."""
    from quad_ftc_ros.reports.reproduction import render

    _writable_page(args.out)
    started = time.monotonic()
    page = render(args.results, args.out)
    print(f'written {page} from {args.results} in {time.monotonic() - started:.1f} s')
    return EXIT_OK


def _page_arguments(parser: argparse.ArgumentParser, results: str) -> None:
    parser.add_argument('--results', type=Path, default=RESULTS_DIR,
                        help=f'{results} (default {RESULTS_DIR})')
    parser.add_argument('--out', type=Path, default=PAGE, help=f'the page (default {PAGE}; '
                        'its figures go beside it, in figures/)')


def _writable_page(page: Path) -> None:
    if not page.parent.is_dir():
        raise QuadFtcError(f'--out {page}: no folder {page.parent}')


def cmd_sweep_faults(args: argparse.Namespace) -> int:
    """Smallest tracking LOE per rotor, in process."""
    from quad_ftc_ros.campaigns.sweeps import fault_envelope, k_grid, physical_bound
    from quad_ftc_ros.core.scenario import load_scenario
    from quad_ftc_ros.reports.tables import ENVELOPE_HEADER, envelope_rows, render_table

    scenarios = [load_scenario(name) for name in args.scenarios]
    bounds = {physical_bound(scenario.model_config()) for scenario in scenarios}
    if len(bounds) > 1:         # refused before the sweep, not after it
        raise QuadFtcError('sweep-faults: these scenarios fly different vehicles (their '
                           'physical bounds differ): sweep them one vehicle at a time')
    bound = bounds.pop()
    envelopes = {scenario.name: fault_envelope(scenario, ks=k_grid(args.step))
                 for scenario in scenarios}
    print(f'physical bound: k >= (m g / 4) / F_max = {bound:.3f}')
    print(render_table(['scenario', *ENVELOPE_HEADER], envelope_rows(envelopes, bound)))
    return EXIT_OK


def cmd_campaign(args: argparse.Namespace) -> int:
    """A campaign on Dask (or one of its runs as a scenario, or its figures)."""
    import yaml

    from quad_ftc_ros.campaigns import engine
    from quad_ftc_ros.campaigns.spec import load_campaign
    from quad_ftc_ros.reports.tables import CAMPAIGN_HEADER, campaign_rows, render_table

    campaign = load_campaign(args.file)
    campaign.check_size()
    out = args.out or Path('bags') / 'campaigns' / campaign.name
    if args.scenario is not None:
        runs = campaign.runs()
        run = next((r for r in runs if _same_run_id(r.run_id, args.scenario)), None)
        if run is None:
            raise QuadFtcError(f'--scenario {args.scenario}: no such run in {campaign.source} '
                               f'(run ids {runs[0].run_id} .. {runs[-1].run_id})')
        campaign.scenario(run)                       # refused here if it does not validate
        print(yaml.safe_dump(run.record, sort_keys=False), end='')
        return EXIT_OK
    if not args.plot_only:
        if args.workers is not None and args.workers < 1:
            raise QuadFtcError(f'--workers {args.workers}: must be >= 1')
        if args.retry_errors and not args.resume:
            raise QuadFtcError('--retry-errors goes with --resume (it reruns the error rows of '
                               'the results already in --out)')
        print(f'campaign {campaign.name}: {_count(campaign.size, "run")} '
              f'({_count(len(campaign.grid), "grid key")}, '
              f'{_count(campaign.draws, "draw")} per cell) -> {engine.results_dir(out)}',
              flush=True)
        done = engine.run_campaign(campaign, out, None, scheduler=args.scheduler,
                                   workers=args.workers, resume=args.resume, chunk=args.chunk,
                                   retry_errors=args.retry_errors)
        if done['computed']:
            print(f'{_count(done["computed"], "run")} on {_count(done["workers"], "worker")} in '
                  f'{done["wall"]:.1f} s ({done["computed"] / done["wall"]:.1f} runs/s, '
                  f'{done["simulated"] / done["wall"]:.0f} simulated s per s)'
                  + (f'; {done["skipped"]} already there' if done['skipped'] else '')
                  + f'; Dask\'s scratch space: {", ".join(done["scratch"])}')
        else:
            print(f'nothing to do: all {done["runs"]} runs are in {engine.results_dir(out)}')
    table = engine.read_results(out)
    print(render_table(CAMPAIGN_HEADER, campaign_rows(list(campaign.grid), table)))
    if args.plot or args.plot_only:
        from quad_ftc_ros.reports.campaign_figures import plot_campaign

        for path in plot_campaign(campaign, table, out / 'figures', metric=args.metric,
                                  axes=args.axes):
            print(f'figure: {path}')
    failed = engine.error_runs(table)
    if failed:
        first = ', '.join(run_id for run_id, _ in failed[:5])
        more = f' and {len(failed) - 5} more' if len(failed) > 5 else ''
        print(f'quad-ftc campaign: {_count(len(failed), "run")} failed (status error): '
              f'{first}{more}; {failed[0][0]}: {failed[0][1]}', file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _same_run_id(run_id: str, given: str) -> bool:
    """c3r07 is c3r7 too: ids compare by their numbers, whatever their zero padding."""
    def numbers(text: str) -> tuple | None:
        if not re.fullmatch(r'([a-z]+\d+)+', text):
            return None
        return tuple((letter, int(digits))
                     for letter, digits in re.findall(r'([a-z]+)(\d+)', text))

    return run_id == given or (numbers(given) is not None and numbers(run_id) == numbers(given))


def _count(number: int, noun: str) -> str:
    """'1 run', '2 runs'."""
    return f'{number} {noun}{"" if number == 1 else "s"}'


CONTROLLER_HELP = ('control law instead of the scenario\'s: ftsmc, lqr, aftsmc or an installed '
                   'plug-in (its default parameters)')
ESTIMATOR_HELP = ("fault estimator instead of the scenario's: mm, ekf, oracle (none runs) or an "
                  'installed plug-in (its default parameters)')
STATE_ESTIMATOR_HELP = ("state estimator instead of the scenario's (its default parameters; the "
                        'scenario needs the sensor suite)')


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``quad-ftc``."""
    parser = argparse.ArgumentParser(
        prog='quad-ftc', description='Fault-tolerant SMC of a quadrotor with delayed feedback.')
    commands = parser.add_subparsers(dest='command', required=True)

    sim = commands.add_parser('sim', help='simulate a scenario in process (no ROS)')
    sim.add_argument('scenario', help='bundled scenario name or path to a scenario YAML file')
    sim.add_argument('--out', type=Path, help='save every signal to this .npz file')
    sim.add_argument('--controller', metavar='LAW', help=CONTROLLER_HELP)
    sim.add_argument('--estimator', metavar='NAME', help=ESTIMATOR_HELP)
    sim.add_argument('--state-estimator', metavar='NAME', help=STATE_ESTIMATOR_HELP)
    sim.set_defaults(func=cmd_sim)

    run = commands.add_parser('run', help='run a scenario through the ROS 2 graph, record a bag')
    run.add_argument('scenario', help='bundled scenario name or path to a scenario YAML file')
    run.add_argument('--bag', type=Path, help='bag folder to create '
                     '(default: bags/<scenario>-<timestamp>)')
    run.add_argument('--realtime', action='store_true', help='integrate on the wall clock')
    run.add_argument('--plot', action='store_true', help='write figures of the bag')
    run.add_argument('--compression', choices=('none', 'zstd'), default='none',
                     help='MCAP chunk compression of the bag')
    run.add_argument('--controller', metavar='LAW', help=CONTROLLER_HELP)
    run.add_argument('--estimator', metavar='NAME', help=ESTIMATOR_HELP)
    run.add_argument('--state-estimator', metavar='NAME', help=STATE_ESTIMATOR_HELP)
    run.add_argument('--markers-every', type=int, default=MARKERS_EVERY, metavar='N',
                     help='the plant publishes /quad/markers (3D view) every N-th step; 0: '
                          f'never (default {MARKERS_EVERY}: 20 Hz at 200 Hz)')
    run.add_argument('--step-timeout', type=float, default=DEFAULT_STEP_TIMEOUT, metavar='S',
                     help='lockstep watchdog: end the run when a step waits longer [s]')
    run.add_argument('--topics', default=DEFAULT_MAP, metavar='MAP',
                     help='topic map: bundled name (sim, mocap) or path')
    run.add_argument('--no-plant', action='store_true',
                     help='no simulated plant: the state comes from the map\'s state_in topic '
                          '(needs --realtime)')
    run.add_argument('--domain', type=int, help='use this ROS_DOMAIN_ID instead of a private one '
                     '(to meet an outside source)')
    run.add_argument('--composed', action='store_true',
                     help='every node in one process on one executor (same topics, same bag; '
                          'much faster)')
    run.add_argument('--live', type=int, nargs='?', const=LIVE_PORT, metavar='PORT',
                     help='serve the run\'s topics to Foxglove while it flies, on a WebSocket '
                          f'server at 127.0.0.1:PORT (default {LIVE_PORT}; the app: Open '
                          'connection, ws://localhost:PORT)')
    run.set_defaults(func=cmd_run)

    sweep = commands.add_parser('sweep', help='parameter sweeps with the in-process loop')
    sweeps = sweep.add_subparsers(dest='sweep', required=True)
    delays = sweeps.add_parser('delays', help='repeat the Table I search (cost in '
                               'quad_ftc_ros.evaluation.criteria)')
    delays.add_argument('--scenario', default='paper_fig4_dsf', help='base scenario')
    delays.add_argument('--states', nargs='*', default=[], help='states to vary (default: all)')
    delays.add_argument('--out', type=Path, default=Path('figures'), help='folder for the PNG')
    delays.set_defaults(func=cmd_sweep_delays)
    faults = sweeps.add_parser('faults', help='smallest LOE k per rotor that still tracks')
    faults.add_argument('scenarios', nargs='*', default=FIG4_PAIR,
                        help='scenarios whose fault is replaced (default: the Fig. 4 pair)')
    faults.add_argument('--step', type=float, default=ENVELOPE_STEP, help='k grid spacing')
    faults.set_defaults(func=cmd_sweep_faults)

    plot = commands.add_parser('plot', help='PNG figures of bags (Fig. 4, Fig. 5, thrusts, '
                               'delays) or of campaign results folders')
    plot.add_argument('bags', nargs='+', type=Path, help='rosbag2 folders, or campaign --out '
                      'folders (figures into their figures/)')
    plot.add_argument('--out', type=Path, default=Path('figures'), help='folder for the PNGs')
    plot.set_defaults(func=cmd_plot)

    compare = commands.add_parser('compare', help='metrics of bags side by side, or of '
                                  'control laws (--laws)')
    compare.add_argument('bags', nargs='*', type=Path, help='rosbag2 folders')
    compare.add_argument('--laws', nargs='+', metavar='LAW',
                         help='compare these laws in process instead (e.g. ftsmc lqr aftsmc)')
    compare.add_argument('--estimators', nargs='+', metavar='NAME',
                         help='compare these fault estimators in process instead (e.g. ekf '
                              'mm): detection, isolation, kind, false alarms, k_hat, cost')
    compare.add_argument('--state-estimators', nargs='+', metavar='NAME',
                         help='compare these state estimators in process instead (e.g. '
                              'ekf): errors, warnings, fallback time, cost')
    compare.add_argument('--plot', type=Path, metavar='DIR',
                         help='with --estimators or --state-estimators: a figure per scenario '
                              'into DIR (k_hat, or the state errors, of each estimator overlaid)')
    compare.add_argument('--scenarios', nargs='+',
                         help="scenarios each flies (default: the paper's four and hover_fault "
                              "for --laws, the paper's four for --estimators, "
                              'hover_fault_suite for --state-estimators)')
    compare.add_argument('--envelope', action='store_true',
                         help='also the fault envelope of each law (about a minute)')
    compare.set_defaults(func=cmd_compare)

    regress = commands.add_parser('regress', help='rerun golden scenarios through the graph '
                                  'and compare with the golden bags')
    regress.add_argument('scenarios', nargs='*', help='golden scenario names (default: all)')
    regress.add_argument('--golden', type=Path, help='golden bag folder (default: bags/golden)')
    regress.add_argument('--tolerance', type=float, default=DEFAULT_TOLERANCE,
                         help='absolute tolerance on every value')
    regress.add_argument('--composed', action='store_true',
                         help='run the graph in one process (same bags, ~3x faster)')
    regress.set_defaults(func=cmd_regress)

    bless_cmd = commands.add_parser('bless', help='re-record golden bags and print what changed')
    bless_cmd.add_argument('scenarios', nargs='*', help='scenario names (default: the four '
                           'paper scenarios)')
    bless_cmd.add_argument('--golden', type=Path, help='golden bag folder (default: bags/golden)')
    bless_cmd.set_defaults(func=cmd_bless)

    replay = commands.add_parser('replay', help="replay a bag's inputs into one real node and "
                                 'compare its outputs')
    replay.add_argument('bag', type=Path, help='rosbag2 folder with the inputs')
    replay.add_argument('--node', required=True,
                        choices=graph.REPLAYABLE)
    replay.add_argument('--against', type=Path, help='bag with the expected outputs '
                        '(default: the same bag)')
    replay.add_argument('--tolerance', type=float, default=DEFAULT_TOLERANCE,
                        help='absolute tolerance on every value')
    replay.set_defaults(func=cmd_replay)

    reproduce = commands.add_parser('reproduce', help='measure everything docs/REPRODUCTION.md '
                                    'states from fresh runs, save the numbers, render the page')
    _page_arguments(reproduce, 'where the numbers go')
    reproduce.add_argument('--bags', type=Path, default=Path('bags'),
                           help='where the fresh bags go')
    reproduce.add_argument('--reuse', type=Path, help='measure from the bags and campaign '
                           'results of an earlier refresh (a reproduce-* folder under --bags) '
                           'instead of recording new ones')
    reproduce.set_defaults(func=cmd_reproduce)

    report = commands.add_parser('report', help='render docs/REPRODUCTION.md and its figures '
                                 'from the saved numbers alone (seconds)')
    _page_arguments(report, 'the saved numbers')
    report.set_defaults(func=cmd_report)

    info = commands.add_parser('info', help='topics, types, counts and duration of a bag')
    info.add_argument('bag', type=Path, help='rosbag2 folder (or its .mcap file)')
    info.set_defaults(func=cmd_info)

    play = commands.add_parser('play', help="publish a bag's messages on the wall clock, like "
                               'ros2 bag play')
    play.add_argument('bag', type=Path, help='rosbag2 folder')
    play.add_argument('--rate', type=float, default=1.0, help='speed factor (2 = twice as fast)')
    play.add_argument('--topics', nargs='*', default=[], help='topics to play (default: all)')
    play.add_argument('--wait', type=int, nargs='?', const=1, default=0, metavar='N',
                      help='first wait until every topic has N subscribers (default 1)')
    play.add_argument('--domain', type=int, help='ROS_DOMAIN_ID to publish on')
    play.set_defaults(func=cmd_play)

    campaign = commands.add_parser(
        'campaign', help='grids and random draws over scenario keys, on Dask (a local cluster, '
        'or a scheduler by address); results in a Parquet dataset')
    campaign.add_argument('file', help='campaign YAML, or a bundled name (msg_configs/campaigns)')
    campaign.add_argument('--scheduler', help='address of a running `dask scheduler`, e.g. '
                          'tcp://127.0.0.1:8786 (default: a LocalCluster on this machine)')
    campaign.add_argument('--workers', type=int, help='LocalCluster worker processes '
                          '(default: one per core)')
    campaign.add_argument('--out', type=Path, help='results folder (default: '
                          'bags/campaigns/NAME)')
    campaign.add_argument('--resume', action='store_true', help='compute only the runs missing '
                          'from --out')
    campaign.add_argument('--retry-errors', action='store_true', help='with --resume: rerun '
                          'the runs whose rows are status error too')
    campaign.add_argument('--chunk', type=int, help='runs per task (default: two tasks per '
                          'worker, 16..512)')
    campaign.add_argument('--scenario', metavar='RUN_ID', help='print that run as a scenario '
                          'file (for quad-ftc sim or run) and exit')
    campaign.add_argument('--plot', action='store_true', help='figures after the run')
    campaign.add_argument('--plot-only', action='store_true', help='figures of the results '
                          'already in --out, no run')
    campaign.add_argument('--metric', default='tracks', help='heat-map metric: tracks (the '
                          'tracking fraction) or a result column, e.g. J')
    campaign.add_argument('--axes', nargs=2, metavar='KEY', help='the two varied keys of the '
                          'heat map (default: the first two)')
    campaign.set_defaults(func=cmd_campaign)

    imported = commands.add_parser('import', help='a PX4 flight log (ULog) as a bag: /imu, '
                                   '/quad/odom, /quad/thrust_cmd and its fault label, on the '
                                   "log's clock")
    imported.add_argument('log', type=Path, help='PX4 ULog file (.ulg)')
    imported.add_argument('--vehicle', required=True, help='vehicle file (a bundled name or a '
                          'path) whose thrust curve turns the PWM into newtons')
    imported.add_argument('--bag', type=Path, required=True, help='new bag folder')
    imported.set_defaults(func=cmd_import)

    identified = commands.add_parser('identify', help="what a flight log's healthy hover "
                                     'tells of its vehicle (thrust scale, inertias, drag), '
                                     'with 95 %% intervals')
    identified.add_argument('log', type=Path, help='PX4 ULog file (.ulg)')
    identified.add_argument('--vehicle', required=True, help='vehicle file to start from (a '
                            'bundled name or a path)')
    identified.add_argument('--out', type=Path, help='new vehicle file of the fits (.yaml)')
    identified.set_defaults(func=cmd_identify)

    fdi = commands.add_parser('fdi', help="a fault estimator over a bag's odometry and "
                              'commands in process, scored against its fault label')
    fdi.add_argument('bag', type=Path, help='bag folder (e.g. of quad-ftc import)')
    fdi.add_argument('--estimator', required=True, help='fault estimator: mm, ekf or a plug-in')
    fdi.add_argument('--vehicle', help="vehicle file (default: the one the bag's record names)")
    fdi.add_argument('--rate', type=float, help="the estimator's rate [Hz] (default: the "
                     "odometry's median period, to the microsecond)")
    fdi.add_argument('--bag', dest='bag_out', type=Path, help='new bag folder for '
                     '/quad/fault_estimate, /quad/fault_stuck_thrust and /diagnostics')
    fdi.set_defaults(func=cmd_fdi)

    recover = commands.add_parser('recover', help='rebuild a bag whose recorder was killed')
    recover.add_argument('bag', type=Path, help='rosbag2 folder without metadata.yaml')
    recover.set_defaults(func=cmd_recover)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; user mistakes end as one line on stderr and exit status 2."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except QuadFtcError as exc:
        print(f'quad-ftc {args.command}: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED


if __name__ == '__main__':
    sys.exit(main())
