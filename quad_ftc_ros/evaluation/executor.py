"""Many runs evaluated in chunks: each chunk stepped together by the batch core, the chunks on
the Dask workers of this machine (a ``distributed.LocalCluster`` on 127.0.0.1) or of an
existing ``dask scheduler``.

The sweeps, the law comparison and the campaigns all run here, with one chunking policy
(``chunk_size``), so there is one path from a question to its numbers.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import sys
import time
from typing import Any, Callable, Iterator, Sequence, TypeVar

import numpy as np

from quad_ftc_ros.core.closed_loop import batch_key, Result, simulate, simulate_batch
from quad_ftc_ros.core.controllers.base import law_attribute
from quad_ftc_ros.core.controllers.registry import law_factory
from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.estimators.host import array_batch_from
from quad_ftc_ros.core.scenario import Scenario
from quad_ftc_ros.core.vehicle import ModelConfig

CONNECT_TIMEOUT = 10.0        # [s] to reach a scheduler given by address
# Runs per chunk: two chunks per worker (one computing while the other's results travel), at
# least MIN_CHUNK (below it scheduling costs more than the batch saves) and at most MAX_CHUNK:
# by ~1000 vehicles numpy's per-call cost is amortised (benchmarks/bench_core.py), and the
# signals a chunk keeps (at most 160 bytes per vehicle and step) stay within ~0.7 GB per
# worker for 20 s runs at 200 Hz.
MIN_CHUNK = 16
MAX_CHUNK = 1024
# Fewer runs than this in a group go one by one: the batch core's cost per step (~1 ms for
# any number of vehicles) is then more than what it saves (measured: 3 s runs of
# paper_fig4_ftsmc batched in 1.45x the time of one by one at 8, 0.75x at 16). A fault
# estimator that steps batches as arrays costs less per vehicle the more vehicles it steps at
# once, so its groups are batched from as few runs as its factory's ``batch_from`` says (ekf 8,
# mm 4: measured there), ARRAY_BATCH for one that says none. Runs on the rig's sensors with the
# inertial EKF, which steps batches as arrays too, pay from 12 as well (hover_fault_suite, one
# by one / batched: 0.92 at 8, 1.43 at 12).
MIN_BATCH = 12
ARRAY_BATCH = 4

T = TypeVar('T')


def chunk_size(runs: int, workers: int) -> int:
    """Runs per chunk: two chunks per worker, within [MIN_CHUNK, MAX_CHUNK]."""
    return int(min(MAX_CHUNK, max(MIN_CHUNK, math.ceil(runs / (2 * max(workers, 1))))))


def evaluate_in_process(evaluate: Callable[[Result], T], scenarios: Sequence[Scenario],
                        config: ModelConfig | None, *, signals: Sequence[str],
                        on_error: Callable[[Scenario, Exception], T] | None = None) -> list[T]:
    """``evaluate`` of every run, in order, in this process: scenarios of equal duration, rate
    and controller stepped together (``simulate_batch``); with the motor model on, a law that
    does not run batches (a plug-in may not), or fewer than MIN_BATCH of
    them (fewer than its ``batch_from`` when their estimator steps batches as arrays),
    one by one. Only
    ``signals``, those ``evaluate`` reads, are kept.

    A batch that raises is run again one by one, so that one bad run does not take the others
    with it; a run whose simulation raises gives ``on_error(scenario, exception)`` (without
    ``on_error`` the exception goes on). ``config`` None: each run's own vehicle."""
    groups: dict[tuple, list[int]] = {}
    for index, scenario in enumerate(scenarios):
        groups.setdefault(batch_key(scenario), []).append(index)
    values: list = [None] * len(scenarios)
    for indices in groups.values():
        group = [scenarios[i] for i in indices]
        group_config = group[0].model_config() if config is None else config
        fewest = array_batch_from(group[0].estimator, ARRAY_BATCH) or MIN_BATCH
        batchable = (law_attribute(law_factory(group[0].controller.name), 'supports_batch')
                     and len(group) >= fewest)
        results = None
        if batchable and not group_config.rotor.enabled:
            try:
                with np.errstate(all='ignore'):      # a diverging run is judged, not reported
                    results = simulate_batch(group, group_config, signals=signals)
            except Exception:
                if on_error is None:
                    raise
        for index, scenario, result in zip(indices, group, results or [None] * len(group)):
            try:
                values[index] = evaluate(result if result is not None
                                         else _simulate_judged(scenario, group_config))
            except Exception as exc:  # a simulation may fail in any way (memory included)
                if on_error is None:
                    raise
                values[index] = on_error(scenario, exc)
    return values


def _simulate_judged(scenario: Scenario, config: ModelConfig) -> Result:
    """``simulate``, where a run whose state leaves the finite numbers (math on floats then
    raises) is given as a run that diverged at once: every signal nan."""
    try:
        with np.errstate(all='ignore'):
            return simulate(scenario, config)
    except (ArithmeticError, ValueError):
        steps = scenario.steps
        nan = np.full((steps, 12), np.nan)
        four = np.full((steps, 4), np.nan)
        return Result(scenario=scenario, config=config, stamps_ns=scenario.stamps_ns(),
                      state=nan, state_delayed=nan, effort=four, thrust_cmd=four,
                      thrust_applied=four, fault_k=four, telemetry={},
                      final_state=np.full(12, np.nan))


def evaluate_runs(evaluate: Callable[[Result], T], scenarios: Sequence[Scenario],
                  config: ModelConfig | None, *, signals: Sequence[str],
                  workers: int | None = None,
                  label: str = 'sweep') -> list[T]:
    """``evaluate`` of the run of every scenario, in order: chunks (``chunk_size``) evaluated
    in process on the Dask workers of this machine; ``workers=1`` evaluates them here."""
    workers = workers or os.cpu_count() or 1
    size = chunk_size(len(scenarios), workers)
    chunks = [list(range(i, min(i + size, len(scenarios))))
              for i in range(0, len(scenarios), size)]
    tasks = [(evaluate, [scenarios[i] for i in chunk], config, tuple(signals))
             for chunk in chunks]
    values: list = [None] * len(scenarios)
    for chunk, evaluated in zip(chunks, map_in_order(_evaluate_task, tasks, workers=workers,
                                                     label=label,
                                                     sizes=[len(c) for c in chunks])):
        for index, value in zip(chunk, evaluated):
            values[index] = value
    return values


def _evaluate_task(task) -> list:
    evaluate, scenarios, config, signals = task
    return evaluate_in_process(evaluate, scenarios, config, signals=signals)


class Progress:
    """Runs done, runs per second and ETA on one line of stderr; when stderr is not a
    terminal, a line every 10 % if ``lines``, else nothing."""

    def __init__(self, total: int, label: str, *, lines: bool = True) -> None:
        self.total, self.label, self.done = total, label, 0
        self.started = time.monotonic()
        self.terminal = sys.stderr.isatty()
        self.lines = lines
        self.reported = 0

    def advance(self, count: int) -> None:
        self.done += count
        elapsed = max(time.monotonic() - self.started, 1e-9)
        rate = self.done / elapsed
        eta = (self.total - self.done) / rate if rate > 0 else math.inf
        line = (f'{self.label}: {self.done}/{self.total} runs, {rate:.1f} runs/s, '
                f'ETA {eta:.0f} s')
        if self.terminal:
            sys.stderr.write(f'\r{line}' + ('\n' if self.done >= self.total else ''))
            sys.stderr.flush()
        elif self.lines and (self.done * 10 // max(self.total, 1) > self.reported
                             or self.done >= self.total):
            self.reported = self.done * 10 // max(self.total, 1)
            print(line, file=sys.stderr, flush=True)


def prepare_worker() -> None:
    """Import what a task needs, once per worker before the first task (a fresh worker
    otherwise spends its first task's first second importing)."""
    from quad_ftc_ros.evaluation import criteria  # noqa: F401


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None):
    """A Dask client: of an existing scheduler at ``scheduler``, else of a LocalCluster on
    127.0.0.1 with ``workers`` single-threaded worker processes (default: one per core)."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise QuadFtcError(f'--scheduler {scheduler}: cannot reach a Dask scheduler within '
                               f'{CONNECT_TIMEOUT:g} s ({type(exc).__name__})') from None
        with client:
            yield client
        return
    # Its HTTP endpoints on a free loopback port: parallel campaigns do not contend for 8787.
    # The scheduler runs in this process: its log would print a block for a failed task,
    # which the caller turns into one line of its own.
    logging.getLogger('distributed').setLevel(logging.CRITICAL)
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, host='127.0.0.1', dashboard_address='127.0.0.1:0',
                           silence_logs=logging.CRITICAL)
    with cluster, Client(cluster, set_as_default=False) as client:
        yield client


_LOCAL: dict[int, Any] = {}        # workers -> (cluster context, client) of this process


def local_client(workers: int):
    """This process's LocalCluster of ``workers`` workers, started once (sweeps call the
    executor many times; a cluster takes a second or two to start)."""
    if workers not in _LOCAL:
        import atexit

        context = dask_client(workers=workers)
        client = context.__enter__()
        client.run(prepare_worker)
        _LOCAL[workers] = (context, client)
        atexit.register(close_local_clusters)
    return _LOCAL[workers][1]


def close_local_clusters() -> None:
    """Stop this process's LocalClusters (they otherwise live until the process exits)."""
    while _LOCAL:
        _, (context, _client) = _LOCAL.popitem()
        context.__exit__(None, None, None)


def map_in_order(function: Callable[[Any], Any], tasks: Sequence[Any], *, workers: int,
                 label: str, sizes: Sequence[int]) -> list:
    """``function(task)`` of every task, in order: on this machine's Dask workers, or here
    when ``workers`` is 1; ``sizes`` (runs per task) drive the progress line."""
    progress = Progress(sum(sizes), label, lines=False)
    if workers <= 1 or len(tasks) <= 1:
        results = []
        for task, size in zip(tasks, sizes):
            results.append(function(task))
            progress.advance(size)
        return results
    results: list = [None] * len(tasks)
    for i, result in as_finished(local_client(workers), function, tasks):
        results[i] = result
        progress.advance(sizes[i])
    return results


def as_finished(client, function: Callable[[Any], Any], tasks: Sequence[Any], *,
                failed: Callable[[Any, BaseException], Any] | None = None
                ) -> Iterator[tuple[int, Any]]:
    """(index of the task, ``function(task)``) for every task, as each finishes on the
    client's workers; a task that raises there (or whose worker is lost) gives
    ``failed(task, exception)`` instead, where given. Each task is sent alone: a map sends
    every task's data in one graph, and a campaign's thousands of scenarios make one of
    10 MB and more, which Dask warns about."""
    from distributed import as_completed

    futures = [client.submit(function, task, pure=False) for task in tasks]
    index = {future.key: i for i, future in enumerate(futures)}
    for future in as_completed(futures, loop=client.loop):
        i = index[future.key]
        try:
            value = future.result()
        except Exception as exc:  # anything the task raised, or the scheduler's KilledWorker
            if failed is None:
                raise
            value = failed(tasks[i], exc)
        yield i, value
