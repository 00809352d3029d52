"""The numbers of docs/REPRODUCTION.md, saved apart from the page: one plain JSON file per
section under ``docs/results/`` (in git), written by ``quad-ftc reproduce`` and read by
``quad-ftc report``, which renders the page and its figures from them alone.

What JSON has no word for is tagged, so that a section reads back exactly what it measured:
a dataclass of the report's own (RESULT_TYPES) as ``{"type": name, "fields": {...}}``, an
array as ``{"array": [...]}``, a tuple as ``{"tuple": [...]}``, a mapping with keys that are
not strings as ``{"items": [[key, value], ...]}``, and inf, -inf and nan as
``{"float": "inf"}``."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from quad_ftc_ros.campaigns.laws import LawRun
from quad_ftc_ros.campaigns.sweeps import DelayCurve
from quad_ftc_ros.core.errors import QuadFtcError
from quad_ftc_ros.core.faults import Fault
from quad_ftc_ros.evaluation.metrics import AxisMetrics, RunMetrics
from quad_ftc_ros.reports.canvas import plain_number

RESULT_TYPES = {cls.__name__: cls for cls in (AxisMetrics, RunMetrics, DelayCurve, LawRun,
                                                    Fault)}


class ResultsError(QuadFtcError):
    """A results folder or file that cannot be rendered from."""


def save(folder: Path, section: str, data: dict) -> Path:
    """Write one section's numbers to ``folder/<section>.json``."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f'{section}.json'
    path.write_text(_lines(tagged(data), depth=2) + '\n')
    return path


def _lines(value: Any, depth: int, indent: str = '') -> str:
    """JSON with the first ``depth`` levels of mappings one entry a line (a diff then shows
    which number or figure moved), compact below."""
    if depth == 0 or not isinstance(value, dict) or not value:
        return json.dumps(value, allow_nan=False)
    inner = indent + ' '
    return '{\n' + ',\n'.join(f'{inner}{json.dumps(key)}: {_lines(item, depth - 1, inner)}'
                               for key, item in value.items()) + f'\n{indent}}}'



def load(folder: Path, section: str) -> dict:
    """One section's numbers, as measured; ResultsError naming the file when it is missing
    or malformed."""
    path = folder / f'{section}.json'
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ResultsError(f'{path}: no such results file (quad-ftc reproduce writes it)') \
            from None
    try:
        return untagged(json.loads(text))
    except (ValueError, KeyError, TypeError) as exc:
        raise ResultsError(f'{path}: malformed results ({exc})') from None


def tagged(value: Any) -> Any:
    """``value`` as plain JSON (module docstring)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        name = type(value).__name__
        if name not in RESULT_TYPES:
            raise TypeError(f'{name} is not a result type')
        return {'type': name, 'fields': {f.name: tagged(getattr(value, f.name))
                                         for f in dataclasses.fields(value)}}
    if isinstance(value, np.ndarray):
        return {'array': tagged(value.tolist())}
    if isinstance(value, tuple):
        return {'tuple': [tagged(v) for v in value]}
    if isinstance(value, list):
        return [tagged(v) for v in value]
    if isinstance(value, dict):
        if all(isinstance(k, str) for k in value):
            return {k: tagged(v) for k, v in value.items()}
        return {'items': [[tagged(k), tagged(v)] for k, v in value.items()]}
    if isinstance(value, (bool, np.bool_, int, np.integer, float, np.floating)):
        return plain_number(value)
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f'{type(value).__name__} is not a result value')


def untagged(value: Any) -> Any:
    """The value ``tagged`` wrote."""
    if isinstance(value, list):
        return [untagged(v) for v in value]
    if not isinstance(value, dict):
        return value
    if set(value) == {'type', 'fields'}:
        return RESULT_TYPES[value['type']](**{k: untagged(v)
                                              for k, v in value['fields'].items()})
    if set(value) == {'array'}:
        return np.array(untagged(value['array']), dtype=float)
    if set(value) == {'tuple'}:
        return tuple(untagged(v) for v in value['tuple'])
    if set(value) == {'items'}:
        return {_key(untagged(k)): untagged(v) for k, v in value['items']}
    if set(value) == {'float'}:
        return float(value['float'])
    return {k: untagged(v) for k, v in value.items()}


def _key(key):
    return tuple(key) if isinstance(key, list) else key
