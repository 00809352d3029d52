"""Counter-based random draws: the numbers of control step k are a pure function of (seed, k).

Every step owns 16 uniforms of the Philox stream keyed by the seed (4 Philox blocks of 4
words): 12 for the sensor noise of the states, 1 for the dropout, 3 for the gusts. Any node
can draw step k alone (``StepDraws``), the in-process loop draws them in chunks, a batch per
vehicle (``BatchDraws``): the same numbers each time, so graph, library and replay agree.
The sensor suite (core.sensor_suite) has a stream of its own (``SUITE_STREAM``), with as many
slots per step as its samples need, so that adding it changes no other draw.
"""

from __future__ import annotations

import functools
from typing import Sequence

import numpy as np

SLOTS = 16
NOISE = slice(0, 12)        # one standard normal per state, paper order
DROPOUT = 12                # one uniform: the sample is lost when it is below the probability
GUST = slice(13, 16)        # one standard normal per world axis
_STREAM = 0x71756164        # second key word: the streams of this project
SUITE_STREAM = 0x73756974   # ... and that of the sensor suite
_CHUNK = 256                # steps drawn at once by the sequential readers
_HALF_ULP = 2.0 ** -54      # moves [0, 1) into (0, 1), where the normal quantile is finite

MAX_SEED = 2 ** 63 - 1      # seeds are ROS int64 parameters


def uniforms(seed: int, first_step: int, steps: int, *, slots: int = SLOTS,
             stream: int = _STREAM) -> np.ndarray:
    """(steps, slots) uniforms in (0, 1) of steps first_step, first_step + 1, ...; ``slots``
    is a multiple of 4 (one Philox block gives 4), so that a step's numbers do not depend on
    where a chunk began."""
    if slots % 4:
        raise ValueError(f'slots per step must be a multiple of 4, got {slots}')
    return _generator(seed, first_step, slots, stream).random((steps, slots)) + _HALF_ULP


def normals(values: np.ndarray) -> np.ndarray:
    """Standard normals from uniforms in (0, 1), one each (inverse CDF: no rejection, so the
    number of uniforms per step is fixed)."""
    return _ndtri()(values)


@functools.cache
def _ndtri():
    # Imported on first use: scipy.special takes 0.15 s, which `quad-ftc --help` and every
    # run without noise or gusts need not pay.
    from scipy.special import ndtri

    return ndtri


class StepDraws:
    """The draws of one seed, step by step; a step's row is (slots,) (default 16)."""

    def __init__(self, seed: int, *, slots: int = SLOTS, stream: int = _STREAM) -> None:
        self.seed, self.slots, self.stream = int(seed), slots, stream
        self._first = -1
        self._rows = np.empty((0, slots))

    def __call__(self, step: int) -> np.ndarray:
        if not self._first <= step < self._first + len(self._rows):
            self._first = step
            self._rows = uniforms(self.seed, step, _CHUNK, slots=self.slots,
                                  stream=self.stream)
        return self._rows[step - self._first]


class BatchDraws:
    """The draws of B seeds at once; a step's row is (slots, B) (default 16; columns of
    unseeded vehicles, ``None`` seeds, are never drawn and read 0.5). Each seed keeps its
    stream: steps read in order continue it chunk after chunk into one buffer (a step's row is
    a view of it, valid until the next chunk), a step out of order starts it there again."""

    def __init__(self, seeds: Sequence[int | None], *, slots: int = SLOTS,
                 stream: int = _STREAM) -> None:
        self.seeds, self.slots, self.stream = list(seeds), slots, stream
        if slots % 4:
            raise ValueError(f'slots per step must be a multiple of 4, got {slots}')
        # (a small chunk: the buffer is reused, and a fresh one of 256 steps for 256 vehicles
        # cost more in page faults than its numbers)
        self._chunk = _BATCH_CHUNK
        self._first = -self._chunk
        self._next = None             # the step the streams continue at
        self._rows = np.full((len(self.seeds), self._chunk, slots), 0.5)
        self._generators: dict[int, np.random.Generator] = {}

    def __call__(self, step: int) -> np.ndarray:
        if not self._first <= step < self._first + self._chunk:
            if step != self._next:
                self._generators = {b: _generator(seed, step, self.slots, self.stream)
                                    for b, seed in enumerate(self.seeds) if seed is not None}
            for b, generator in self._generators.items():
                generator.random(out=self._rows[b])
                self._rows[b] += _HALF_ULP
            self._first, self._next = step, step + self._chunk
        return self._rows[:, step - self._first].T


_BATCH_CHUNK = 32             # steps a BatchDraws draws at once


def _generator(seed: int, first_step: int, slots: int, stream: int) -> np.random.Generator:
    """The stream of ``seed`` from step ``first_step`` on (``uniforms``' numbers)."""
    return np.random.Generator(np.random.Philox(
        key=[int(seed), stream], counter=[int(first_step) * (slots // 4), 0, 0, 0]))
