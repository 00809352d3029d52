"""The measurement model of the feedback path (docs/SCENARIOS.md: ``sensors``), applied to
the true state before the per-state delays: measured = state + bias + std x white noise, and a
dropped sample (probability ``dropout``) replaced by the previous measurement, which the delay
line then holds in its place. The first sample is never dropped: nothing precedes it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from quad_ftc_ros.core.model import STATE_SIZE
from quad_ftc_ros.core.randomness import DROPOUT, NOISE, normals


@dataclasses.dataclass(frozen=True)
class SensorModel:
    """Noise std and bias per state (paper order, SI units) and the dropout probability."""

    noise: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(STATE_SIZE))
    bias: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(STATE_SIZE))
    dropout: float = 0.0

    @property
    def enabled(self) -> bool:
        """False for perfect sensors: the feedback is the true state."""
        return bool(np.any(self.noise) or np.any(self.bias) or self.dropout)

    def __eq__(self, other) -> bool:
        return (isinstance(other, SensorModel) and np.array_equal(self.noise, other.noise)
                and np.array_equal(self.bias, other.bias) and self.dropout == other.dropout)

    def __hash__(self) -> int:
        return hash((self.noise.tobytes(), self.bias.tobytes(), self.dropout))


class Sensors:
    """The model stepped over a run: ``measure(draws of step k, true state) -> measured``.

    One vehicle: noise, bias (12,), dropout a float, states (12,); a batch: (12, B), (12, B),
    (B,) and (12, B). The arithmetic is elementwise, so both give the same numbers.
    """

    def __init__(self, noise, bias, dropout) -> None:
        self.noise, self.bias, self.dropout = noise, bias, dropout
        self.last: np.ndarray | None = None

    @classmethod
    def of(cls, model: SensorModel) -> 'Sensors':
        """One vehicle's sensors."""
        return cls(model.noise, model.bias, model.dropout)

    @classmethod
    def batch(cls, models: list[SensorModel]) -> 'Sensors':
        """B vehicles' sensors."""
        return cls(np.stack([m.noise for m in models], axis=-1),
                   np.stack([m.bias for m in models], axis=-1),
                   np.array([m.dropout for m in models]))

    def measure(self, draws: np.ndarray, state: np.ndarray) -> np.ndarray:
        """The measurement of one step from its draws ((16,) or (16, B)) and the true state."""
        measured = state + self.bias + self.noise * normals(draws[NOISE])
        if self.last is not None:
            measured = np.where(draws[DROPOUT] < self.dropout, self.last, measured)
        self.last = measured
        return measured
