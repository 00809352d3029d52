"""The known trajectory the test sensor publishes (no imports with side effects)."""

from __future__ import annotations

import numpy as np


def trajectory(t: float) -> np.ndarray:
    """A smooth, distinct value for every state component (paper order)."""
    return np.array([np.sin(0.5 * t), 0.5 * np.cos(0.5 * t), np.cos(0.5 * t),
                     -0.5 * np.sin(0.5 * t), 1.0 + 0.1 * t, 0.1, 0.1 * np.sin(t),
                     0.1 * np.cos(t), 0.1 * np.cos(t), -0.1 * np.sin(t), 0.2 * t, 0.2])
