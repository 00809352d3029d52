"""Errors raised on purpose, each one line meant for the user, the exit statuses that every
command and node of the package ends with, and the signal that asks a node for its stacks."""

from __future__ import annotations

import signal
from typing import Any, Iterable

from quad_ftc_ros.core.timebase import NS_PER_S

EXIT_OK = 0             # done
EXIT_FAILED = 1         # a node or a plug-in failed, or a check of the run did not pass
EXIT_BAD_INPUT = 2      # a user mistake: a bad file, option or parameter; nothing was started
EXIT_INTERRUPTED = 130  # SIGINT or SIGTERM
# asks a node process for its threads' stacks, into its log (nodes/main.py, run/processes.py)
STACK_SIGNAL = signal.SIGUSR1


def plain(values: Iterable[Any] | Any) -> str:
    """Numbers as a user reads them in a failure line: ``[1, nan, 0.5]``, not numpy reprs."""
    try:
        items = list(values)
    except TypeError:
        items = None
    if items is None:
        return _plain_number(values)
    return '[' + ', '.join(_plain_number(v) for v in items) + ']'


def _plain_number(value: Any) -> str:
    try:
        return f'{float(value):.6g}'
    except (TypeError, ValueError):
        return repr(value)


class QuadFtcError(Exception):
    """Base class of every error the project raises on purpose."""


class PluginError(QuadFtcError):
    """A plug-in raised, or gave a value that cannot be used, at run time: which one, at which
    stamp, and why. Subclasses name the ``kind`` and what was done ``then``."""

    kind = 'plug-in'
    then = 'it was not used from then on'

    def __init__(self, name: str, stamp_ns: int, reason: str) -> None:
        self.name, self.stamp_ns, self.reason = name, int(stamp_ns), reason
        super().__init__(f'{self.kind} {name!r} at {stamp_ns / NS_PER_S:.3f} s: {reason}')

    @property
    def failure(self) -> str:
        """The failure as a run reports it once it is over."""
        return (f'{self.kind} {self.name!r} failed at {self.stamp_ns / NS_PER_S:.3f} s: '
                f'{self.reason}; {self.then}')


class ConfigError(QuadFtcError):
    """A configuration file or value is invalid.

    Attributes:
        source: File (or parameter namespace) the value came from.
        key: Dotted key of the offending value.
        reason: Why the value is refused.
    """

    def __init__(self, source: str, key: str, reason: str) -> None:
        self.source = source
        self.key = key
        self.reason = reason
        where = f'{source}: {key}' if key else source
        super().__init__(f'{where}: {reason}')
