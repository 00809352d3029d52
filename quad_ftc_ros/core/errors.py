"""Exceptions raised by the core; each carries one line meant for the user."""

from __future__ import annotations


class QuadFtcError(Exception):
    """Base class of every error the project raises on purpose."""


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
