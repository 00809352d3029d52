"""Figures as data: the figure code draws on a stand-in for matplotlib's figure and axes that
keeps every call (with its arrays, thinned to what a plot shows), so a figure can be saved
with the numbers it came from and drawn again from them (``quad-ftc report``). ``savefig``
draws the PNG at once and keeps the figure's calls in ``SKETCHES`` under its file name.

Kept per call: the method, its arguments and keywords, where a line's array of more than
``MOST_POINTS`` points is thinned to that many (every n-th and the last, the same n for every
array of one call) and numbers keep 6 significant digits; an axes or a value a call returned
(an image for a colour bar) is named by its index."""

from __future__ import annotations

import math
import os
from pathlib import Path
import tempfile
from typing import Any

import numpy as np

# matplotlib keeps its font cache under the user's home unless told otherwise: ours stays in
# the temporary folder (nothing of ours in $HOME unless a user sets MPLCONFIGDIR).
os.environ.setdefault('MPLCONFIGDIR', str(Path(tempfile.gettempdir()) / 'quad_ftc_ros' /
                                          'matplotlib'))

MOST_POINTS = 1000
LINES = ('plot', 'semilogy', 'semilogx', 'loglog')     # the calls whose arrays are thinned
DIGITS = 6
SKETCHES: dict[str, dict] = {}       # file name -> the figure's calls, as saved


def subplots(nrows: int = 1, ncols: int = 1, **kwargs):
    """As ``matplotlib.pyplot.subplots``: (figure, axes), each a recorder."""
    figure = Sketch(nrows, ncols, kwargs)
    axes = np.empty((nrows, ncols), dtype=object)
    for i in range(nrows * ncols):
        axes.flat[i] = figure.axes[i]
    if not kwargs.get('squeeze', True):
        return figure, axes
    return figure, axes.flat[0] if axes.size == 1 else axes.squeeze()


def close(_figure) -> None:
    """Nothing to free: a sketch is data."""


class Returned:
    """What a recorded call returned, for a later call to pass back (a colour bar's image)."""

    def __init__(self, index: int) -> None:
        self.index = index


class _Recorder:
    def __init__(self, sketch: Sketch, target: Any) -> None:
        self._sketch, self._target = sketch, target

    def __getattr__(self, name: str):
        if name.startswith('_'):
            raise AttributeError(name)

        def call(*args, **kwargs):
            return self._sketch.record(self._target, name, args, kwargs)
        return call


class Axes(_Recorder):
    """One axes of a sketch."""


class Sketch(_Recorder):
    """A figure as the calls made on it."""

    def __init__(self, nrows: int, ncols: int, kwargs: dict) -> None:
        super().__init__(self, 'figure')
        self.layout = {'nrows': nrows, 'ncols': ncols, **kwargs}
        self.axes = [Axes(self, i) for i in range(nrows * ncols)]
        self.calls: list[list] = []

    def record(self, target, name: str, args, kwargs):
        self.calls.append([target, name, *(_thinned(args, kwargs) if name in LINES else
                                           (_plain(list(args)), _plain(kwargs)))])
        return Returned(len(self.calls) - 1)       # draw() keeps every call's return value

    def savefig(self, path, **kwargs) -> None:
        path = Path(path)
        spec = {'layout': _plain(self.layout), 'calls': self.calls, 'save': _plain(kwargs)}
        SKETCHES[path.name] = spec
        draw(spec, path)


def _thinned(args, kwargs) -> tuple[list, dict]:
    lengths = [len(v) for v in (*args, *kwargs.values())
               if isinstance(v, (np.ndarray, list, tuple)) and np.ndim(v) == 1]
    longest = max(lengths, default=0)
    every = max(1, math.ceil(longest / MOST_POINTS))

    kept = np.unique(np.r_[0:longest:every, longest - 1]) if longest else None  # the ends

    def thin(value):
        if every > 1 and isinstance(value, (np.ndarray, list, tuple)) and np.ndim(value) == 1 \
                and len(value) == longest:
            return np.asarray(value)[kept]
        return value
    return ([_plain(thin(a)) for a in args],
            {k: _plain(thin(v)) for k, v in kwargs.items()})


def _plain(value):
    """JSON-able: arrays to lists, numbers to DIGITS significant digits, non-finite tagged."""
    if isinstance(value, Returned):
        return {'returned': value.index}
    if isinstance(value, Axes):
        return {'axes': value._target}
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple, range)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return plain_number(value, DIGITS)


def plain_number(value, digits: int | None = None):
    """A number as JSON has it (to ``digits`` significant digits if given; inf, -inf and nan
    tagged ``{"float": "inf"}``); anything else as it is."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if not math.isfinite(value):
            return {'float': str(value)}
        return value if digits is None else float(f'{value:.{digits}g}')
    return value


def _live(value, axes, returned):
    if isinstance(value, dict):
        if set(value) == {'float'}:
            return float(value['float'])
        if set(value) == {'axes'}:
            return axes[value['axes']]
        if set(value) == {'returned'}:
            return returned[value['returned']]
        return {k: _live(v, axes, returned) for k, v in value.items()}
    if isinstance(value, list):
        items = [_live(v, axes, returned) for v in value]
        numeric = items and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                for v in items)
        return np.array(items, dtype=float) if numeric else items
    return value


def draw(spec: dict, path: Path) -> Path:
    """Draw a sketch with matplotlib into ``path`` (PNG)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    layout = dict(spec['layout'])
    nrows, ncols = layout.pop('nrows'), layout.pop('ncols')
    layout['squeeze'] = False
    figure, grid = plt.subplots(nrows, ncols, **layout)
    axes = list(grid.flat)
    returned = []
    for target, name, args, kwargs in spec['calls']:
        owner = figure if target == 'figure' else axes[target]
        args = [_live(a, axes, returned) for a in args]
        kwargs = {k: _live(v, axes, returned) for k, v in kwargs.items()}
        returned.append(getattr(owner, name)(*args, **kwargs))
    figure.savefig(path, **spec['save'])
    plt.close(figure)
    return path
