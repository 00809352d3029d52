"""External force on the vehicle (docs/SCENARIOS.md: ``disturbance``): a constant part plus
first-order Gauss-Markov gusts per world axis, held over each control period.

The gust is sampled exactly at the control steps: g_0 = std n_0 (the process starts in its
stationary distribution), g_k = a g_(k-1) + std sqrt(1 - a^2) n_k with a = exp(-T / tau), so its
std is ``std`` at every step and its autocorrelation a^|k - j|.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from quad_ftc_ros.core.randomness import GUST, normals


@dataclasses.dataclass(frozen=True)
class Disturbance:
    """Constant force [N] and gust std [N] per world axis, gust time constant tau [s]."""

    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gust_std: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tau: float = 1.0

    @property
    def enabled(self) -> bool:
        """False when no force acts (the topic and the array are then absent)."""
        return any(self.force) or any(self.gust_std)

    def record(self) -> dict:
        """In scenario syntax."""
        return {'force': list(self.force), 'gust': {'std': list(self.gust_std), 'tau': self.tau}}


class Wind:
    """The force of each step in order: ``force(draws of step k) -> (3,) or (3, B)`` [N]."""

    def __init__(self, force, gust_std, tau, period_s: float) -> None:
        self.constant = np.asarray(force, dtype=float)
        self.std = np.asarray(gust_std, dtype=float)
        self.a = np.exp(-period_s / np.asarray(tau, dtype=float))
        self.drive = self.std * np.sqrt(1.0 - self.a * self.a)
        self.gust: np.ndarray | None = None

    @classmethod
    def of(cls, disturbance: Disturbance, period_s: float) -> 'Wind':
        """One vehicle's wind."""
        return cls(disturbance.force, disturbance.gust_std, disturbance.tau, period_s)

    @classmethod
    def batch(cls, disturbances: list[Disturbance], period_s: float) -> 'Wind':
        """B vehicles' wind: (3, B) forces."""
        return cls(np.array([d.force for d in disturbances]).T,
                   np.array([d.gust_std for d in disturbances]).T,
                   np.array([d.tau for d in disturbances]), period_s)

    def force(self, draws: np.ndarray | None) -> np.ndarray:
        """The force of the next step, from that step's draws ((16,) or (16, B); None for a
        run that draws nothing, whose wind has no gusts)."""
        noise = 0.0 if draws is None else normals(draws[GUST])
        if self.gust is None:
            self.gust = self.std * noise
        else:
            self.gust = self.a * self.gust + self.drive * noise
        return self.constant + self.gust

