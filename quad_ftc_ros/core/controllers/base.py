"""The controller seam: what a control law is, what it is given and what it returns.

A law maps (time, the 12-state feedback it is given, the reference) to the efforts U1..U4. The
mixer (eq. 13) and the thrust limits are outside it, shared by every law. A law is built by a
factory called as ``factory(vehicle, params, control_rate=..., xp=...)``; the factory (usually
the law's class) carries ``Params``, the frozen dataclass of its parameters.

Optional attributes a law may define (``ControlLaw`` lists them with their defaults):
- ``telemetry``: name -> width of the extra signals its outputs carry (recorded in process);
- ``detection_delay`` [s]: > 0 makes the law active: at stamp t it is given the fault state
  Delta(t - detection_delay) (at least one control period) and may hand the mixer an
  effectiveness estimate;
- ``supports_batch``: True when it also runs B vehicles at once with ``xp=BATCH``;
- ``retune(params)``: new parameters while it runs (else a change is refused).
"""

from __future__ import annotations

import types
from typing import Any, Mapping, NamedTuple, Protocol, runtime_checkable

from quad_ftc_ros.core.reference import Reference

NO_TELEMETRY: Mapping[str, Any] = types.MappingProxyType({})


# NamedTuples rather than dataclasses: one of each is made every control step.
class LawInputs(NamedTuple):
    """What the host knows besides the state and the reference at one step."""

    last_thrusts: Any          # F1..F4 [N] the mixer commanded at the previous step
    fault_k: Any = None        # reported Delta diagonal, (4,); only for active laws
    stuck: Any = None          # reported stuck thrusts [N], nan where not stuck; active only
    # (4,) bool when a fault estimator gives fault_k (k_hat where declared faulty, else 1):
    # the rotors it declared; None when the fault state is the injector's (the oracle)
    decided: Any = None


class LawOutput(NamedTuple):
    """One update of a law."""

    efforts: Any                                  # U1 [N], U2 [N], U3 [N], U4 [N m]
    telemetry: Mapping[str, Any] = NO_TELEMETRY   # the law's own signals, by name
    effectiveness: Any = None   # k_hat per rotor for the mixer (active laws), None: healthy
    stuck: Any = None           # known stuck thrusts [N] for the mixer, nan where not stuck


@runtime_checkable
class ControlLaw(Protocol):
    """A control law as the host drives it."""

    def update(self, stamp_ns: int, state: Any, reference: Reference,
               inputs: LawInputs) -> LawOutput:
        """Efforts for the state measured (maybe delayed) at ``stamp_ns`` [integer ns]."""

    def reset(self) -> None:
        """Forget every internal state (integrals, filters, the last stamp)."""


OPTIONAL_ATTRIBUTES = {'telemetry': {}, 'detection_delay': 0.0, 'supports_batch': False}


def law_attribute(law: Any, name: str) -> Any:
    """An optional attribute of a law, or its default."""
    return getattr(law, name, OPTIONAL_ATTRIBUTES[name])
