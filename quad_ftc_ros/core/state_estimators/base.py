"""The state-estimator seam: what a state estimator is given each step and what it returns.

A state estimator maps each control step's stamp and the sensor samples delivered in that step
(IMU and motion capture, core.sensor_suite, each stamped with the time it describes) to the
12-state estimate of that stamp (paper order), one standard deviation per state, and the names
of the sensor warnings it raises now (``mocap_lost``, ``mocap_frozen``, ...; empty when all is
well). It is given nothing a vehicle lacks: no true state, no fault state. It is built by a
factory called as ``factory(vehicle, params, control_rate=..., initial_state=...)``
(``initial_state``: the scenario's, its prior); the factory carries ``Params``, a frozen
dataclass with ``validate()``. A factory whose ``batches`` is True is built once per batch of
vehicles with ``initial_state`` of shape (12, B): its ``update`` is then given the step's two
``core.sensor_suite.SampleBatch``es and returns (12, B) states and std and B warning tuples.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol, runtime_checkable


class StateEstimate(NamedTuple):
    """One step's estimate."""

    state: Any                   # (12,) paper order, SI units
    std: Any                     # (12,) one standard deviation of each
    warnings: tuple[str, ...]    # the sensor warnings raised now, by name


@runtime_checkable
class StateEstimator(Protocol):
    """A state estimator as the host drives it."""

    def update(self, stamp_ns: int, imu: list, mocap: list) -> StateEstimate:
        """The estimate at ``stamp_ns`` [integer ns] from the samples delivered since the
        previous call (lists of ImuSample and MocapSample, in stamp order)."""

    def reset(self) -> None:
        """Forget everything: back to the prior."""
