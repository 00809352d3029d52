"""Control laws by name: the built-ins and the plug-ins other packages install.

A plug-in is an entry point of the group ``quad_ftc_ros.controllers`` (name -> factory), e.g. in
its ``pyproject.toml``: ``[project.entry-points."quad_ftc_ros.controllers"]`` with
``hover = "my_pkg.law:HoverLaw"``. A law's parameters are its factory's ``Params`` dataclass:
its field defaults, then ``msg_configs/controllers/<name>.yaml`` where that file exists (after
those of the laws named in the factory's ``defaults_from``), then what the scenario gives
(``core.plugins``, shared with the estimators).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from quad_ftc_ros.core.plugins import PluginKind, PluginSpec

# name -> module:attribute of the factory. Adding a built-in law is one line here.
BUILTIN = {
    'ftsmc': 'quad_ftc_ros.core.controllers.ftsmc:FtSmc',
    'lqr': 'quad_ftc_ros.core.controllers.lqr:Lqr',
    'aftsmc': 'quad_ftc_ros.core.controllers.aftsmc:ActiveFtSmc',
}
ENTRY_POINT_GROUP = 'quad_ftc_ros.controllers'
DEFAULT_LAW = 'ftsmc'


@dataclasses.dataclass(frozen=True)
class ControllerSpec(PluginSpec):
    """Which law runs, with which (validated) parameters."""


LAWS = PluginKind('controller', ENTRY_POINT_GROUP, BUILTIN, 'controllers', DEFAULT_LAW,
                  spec=ControllerSpec, noun='law')


def known_laws() -> list[str]:
    """Every law that can be named: built-ins first, then plug-ins."""
    return LAWS.known()


def law_factory(name: str) -> Any:
    """The factory of law ``name``; a ConfigError when unknown or it cannot be imported."""
    return LAWS.factory(name)


def default_params(name: str) -> dict[str, Any]:
    """The YAML defaults of a law, checked against its Params."""
    return LAWS.default_params(name)


def parse_controller(value: Any, source: str, key: str = 'controller') -> ControllerSpec:
    """A scenario's ``controller`` value (a name, or ``{name, params}``) as a ControllerSpec."""
    return LAWS.parse(value, source, key)


def build_law(spec: ControllerSpec, vehicle, *, control_rate: float, xp) -> Any:
    """The law of ``spec``; a ConfigError naming the law when its factory raises."""
    return LAWS.build(spec, vehicle, control_rate=control_rate, xp=xp)
