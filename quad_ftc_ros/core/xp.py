"""Two array namespaces for one set of equations: Python floats for one vehicle, numpy for many.

The dynamics, the control law and the mixer are written once against ``xp``. With SCALAR every
quantity is a float, which is the fastest for a single run (no numpy call per operation); with
BATCH every quantity is a (B,) array holding B vehicles, which is how sweeps step many
scenarios at once. Branches are written as ``xp.where`` so that both namespaces take them.
"""

from __future__ import annotations

import math
import types

import numpy as np


def _where(condition, if_true, if_false):
    return if_true if condition else if_false


def _clip(value, low, high):
    return min(high, max(low, value))


def _sign(value):
    return float((value > 0.0) - (value < 0.0))


def _array_clip(value, low, high):
    # np.clip's Python layers cost more than the two ufuncs for (B,) arrays.
    return np.minimum(np.maximum(value, low), high)


SCALAR = types.SimpleNamespace(
    name='scalar', cos=math.cos, sin=math.sin, asin=math.asin, sqrt=math.sqrt,
    hypot=math.hypot, minimum=min, maximum=max, abs=abs, clip=_clip, sign=_sign,
    where=_where, all=bool,
    unstack=lambda values: np.asarray(values, dtype=float).tolist(),
    stack=np.array,
)

BATCH = types.SimpleNamespace(
    name='batch', cos=np.cos, sin=np.sin, asin=np.arcsin, sqrt=np.sqrt,
    hypot=np.hypot, minimum=np.minimum, maximum=np.maximum, abs=np.abs, clip=_array_clip,
    sign=np.sign, where=np.where, all=np.all,
    unstack=list,   # (n, B) -> n rows of (B,)
    stack=np.array,
)
