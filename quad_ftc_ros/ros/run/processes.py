"""The processes of a run, supervised: started in their own sessions, watched, stopped."""

from __future__ import annotations

from pathlib import Path
import re
import signal
import subprocess
import sys
import time

from quad_ftc_ros.core.errors import EXIT_FAILED, EXIT_OK, STACK_SIGNAL
from quad_ftc_ros.ros import graph

COMPOSED = 'composed'         # the one process of --composed
# [s] a node has to exit after SIGINT before it is killed: more than its own teardown limit
# (nodes/main.py, TEARDOWN_LIMIT), so a node slow to shut down on a busy machine ends itself
STOP_GRACE = 8.0
RECORDER_GRACE = 10.0        # [s] the other finishers have after the first finished
STACK_WAIT = 2.0             # [s] at most, for a node's stacks before it is killed
# faulthandler's lines: a thread's header, then its frames, the innermost first
THREAD_HEADER = re.compile(r'^(Current thread|Thread) 0x[0-9a-f]+ \(most recent call first\):$',
                           re.MULTILINE)
FRAME = re.compile(r'^  File "(?P<path>.*)", line (?P<line>\d+) in (?P<function>\S+)$')


def run_notice(text: str) -> None:
    """One line on stderr from `quad-ftc run`, named so, like every line the user reads
    about a failure (the nodes' own lines name the node)."""
    print(f'quad-ftc run: {text}', file=sys.stderr, flush=True)


def last_lines(path: Path, count: int = 5) -> list[str]:
    """The last non-empty lines of a log file."""
    try:
        lines = path.read_text(errors='replace').splitlines()
    except OSError:
        return []
    return [line for line in lines if line.strip()][-count:]


class ProcessGroup:
    """The processes of one run: one per node, or one for all (``composed``)."""

    def __init__(self, params_file: Path, run_dir: Path, env: dict[str, str],
                 nodes: list[str], *, composed: bool = False) -> None:
        self.params_file, self.run_dir, self.env, self.nodes = params_file, run_dir, env, nodes
        self.composed = composed
        self.processes: dict[str, subprocess.Popen] = {}
        self.killed: list[str] = []         # what stop() had to SIGKILL, each with where it was

    def log_path(self, name: str) -> Path:
        """Where a node's stdout and stderr go."""
        return self.run_dir / f'{name}.log'

    def start(self) -> None:
        """Start the processes, each in its own session (Ctrl-C is ours to pass)."""
        commands = ({COMPOSED: ['quad_ftc_ros.ros.run.composed', *self.nodes]} if self.composed
                    else {name: [graph.node(name).module] for name in self.nodes})
        for name, module_and_args in commands.items():
            with open(self.log_path(name), 'w') as log:
                self.processes[name] = subprocess.Popen(
                    [sys.executable, '-m', *module_and_args, '--ros-args', '--params-file',
                     str(self.params_file)],
                    stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                    env=self.env, start_new_session=True)

    def exited(self) -> dict[str, int]:
        """Nodes that have exited, with their status."""
        return {name: proc.returncode for name, proc in self.processes.items()
                if proc.poll() is not None}

    def interrupt(self, names=None) -> None:
        """SIGINT the processes (of ``names``, default all) that are still running."""
        for name, proc in self.processes.items():
            if (names is None or name in names) and proc.poll() is None:
                proc.send_signal(signal.SIGINT)

    def stop(self) -> None:
        """SIGINT every node still running, then SIGKILL what outlives the grace."""
        self.interrupt()
        deadline = time.monotonic() + STOP_GRACE
        for name, proc in self.processes.items():
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                where = self.stuck_at(name, proc)
                proc.kill()
                proc.wait()
                self.killed.append(f'{name} (stuck in {where})' if where else name)

    def stuck_at(self, name: str, proc: subprocess.Popen) -> str | None:
        """Where a node that outlived its grace is stuck: the innermost frame of the thread
        that ran its stack dump (STACK_SIGNAL), read from its log once the dump has begun
        and one poll more (faulthandler writes it at once); STACK_WAIT at most; None
        without one."""
        log = self.log_path(name)
        if not log.exists():
            return None
        start = log.stat().st_size
        proc.send_signal(STACK_SIGNAL)
        deadline, begun = time.monotonic() + STACK_WAIT, False
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
            with open(log, 'rb') as file:
                file.seek(start)
                dump = file.read().decode(errors='replace')
            if begun:
                return innermost_frame(dump)
            begun = THREAD_HEADER.search(dump) is not None
        return None


def innermost_frame(dump: str) -> str | None:
    """'folder/file.py:line in function': the first frame of the dump's current thread (else
    of its first thread); None where the dump has none."""
    threads: list[tuple[bool, list[re.Match]]] = []
    for line in dump.splitlines():
        header = THREAD_HEADER.match(line)
        if header:
            threads.append((header.group(1) == 'Current thread', []))
        elif threads and (frame := FRAME.match(line)):
            threads[-1][1].append(frame)
    threads = [(current, frames) for current, frames in threads if frames]
    if not threads:
        return None
    frame = next((frames for current, frames in threads if current), threads[0][1])[0]
    path = Path(frame.group('path'))
    return f'{path.parent.name}/{path.name}:{frame.group("line")} in {frame.group("function")}'


def killed_notice(killed: list[str]) -> str:
    """What the run says of the nodes it had to kill (ProcessGroup.killed)."""
    return f'the run killed {", ".join(killed)} at its end'


def cleanup_notice(removed: int, killed: list[str]) -> str:
    """What the run says of the Fast DDS files it removed after it: what happened, not a
    guess at who left them."""
    return (f'removed {removed} Fast DDS shared-memory file{"s" if removed != 1 else ""} '
            'that no live process used' + (f' ({killed_notice(killed)})' if killed else ''))


def exit_report(group: ProcessGroup, name: str, code: int) -> tuple[str, list[str]]:
    """(headline, the log lines shown under it) of a node that exited with ``code``: of its
    last log lines, the warnings and errors, or its other lines where it gave none."""
    lines = last_lines(group.log_path(name))
    errors = [line for line in lines if '[ERROR]' in line or ' error: ' in line]
    if code < 0:       # killed: its log ends wherever it was, with no word of why
        headline = f'node {name} was killed by {signal.Signals(-code).name}'
        headline += f': {errors[-1]}' if errors else ' (no error in its log)'
        rest = [line for line in lines if line not in errors[-1:]]
    else:
        cause = errors[-1] if errors else lines[-1] if lines else 'no log output'
        headline = f'node {name} exited (status {code}): {cause}'
        rest = [line for line in lines if line != cause]
    warned = [line for line in rest if '[WARN]' in line or '[ERROR]' in line
              or ' error: ' in line]
    return headline, warned or rest


def supervise(group: ProcessGroup, finishers: tuple[str, ...], *,
              stop_others: bool = True) -> int:
    """Wait for the finishers (plant, recorder) to end; any other exit is a failure.

    In lockstep, once the first finisher is done the others have nothing left to do: with
    ``stop_others`` they are asked to stop then (each flushes what it published before it
    exits), so that their shutdown overlaps the recorder's closing of the bag. On the wall
    clock the plant's last state may still be on its way round the loop when the plant ends:
    there (``stop_others`` false) the others run until the recorder has everything.
    """
    first_done_at = None
    while True:
        exited = group.exited()
        for name, code in exited.items():
            if code == 0 and (name in finishers or first_done_at is not None):
                continue         # done, or stopped because the run was
            headline, lines = exit_report(group, name, code)
            run_notice(headline)
            for line in lines:
                print(f'  {name}: {line}', file=sys.stderr)
            return EXIT_FAILED
        done = [name for name in finishers if name in exited]
        if len(done) == len(finishers):
            return EXIT_OK
        if done and first_done_at is None:
            first_done_at = time.monotonic()
            if stop_others:
                group.interrupt([name for name in group.processes if name not in finishers])
        if first_done_at is not None and time.monotonic() - first_done_at > RECORDER_GRACE:
            waiting = next(name for name in finishers if name not in done)
            run_notice(f'node {waiting} did not finish within {RECORDER_GRACE:g} s of '
                       f'node {done[0]}')
            return EXIT_FAILED
        time.sleep(0.02)


