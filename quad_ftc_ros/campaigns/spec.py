"""Campaign files (docs/SCENARIOS.md, Campaigns): a base scenario, fixed overrides, a grid and
random draws of dotted scenario keys, expanded into runs with stable ids and their own seeds.

A dotted path addresses the base scenario as its record (``Scenario.record``) has it, so
``delays.x`` over a named table sets that state's delay and keeps the table's others, and
``faults.0.k`` is the first fault's k. Two campaign-only paths: ``delays.scale`` multiplies
every delay of the base (rounded to whole control periods), and a new ``controller.name``
(``estimator.name``, ``state_estimator.name``) without ``controller.params`` (``...params``)
flies that law (runs that estimator) with its own defaults. Each run's scenario is
validated like a scenario file, so a bad value is refused naming the campaign, the run and the
key. Pure Python and numpy: no Dask here.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from quad_ftc_ros.core.closed_loop import available_memory
from quad_ftc_ros.core.delays import NAMED_DELAYS
from quad_ftc_ros.core.errors import ConfigError
from quad_ftc_ros.core.params import as_float, bundled_names, load_yaml, resolve_config_file
from quad_ftc_ros.core.randomness import MAX_SEED
from quad_ftc_ros.core.scenario import load_scenario, parse_scenario, Scenario

KEYS = ('name', 'description', 'base', 'set', 'grid', 'random')
RANDOM_KEYS = ('n', 'seed', 'vary')
DISTRIBUTIONS = ('uniform', 'normal', 'choice', 'integers')
SCALE = 'delays.scale'
# What one run holds in memory while a campaign is expanded and run: its scenario record
# (6.8 kB), its validated Scenario (3.9 kB) and its row, measured on fdi_mc, with room.
RUN_BYTES = 16_000


@dataclasses.dataclass(frozen=True)
class Run:
    """One run of a campaign: its id, the value of every varied key, its scenario record."""

    run_id: str
    values: dict[str, Any]          # dotted path -> value, in the campaign's key order
    record: dict[str, Any]          # scenario syntax, ready for parse_scenario


@dataclasses.dataclass(frozen=True)
class Campaign:
    """A validated campaign file."""

    name: str
    base: str                       # bundled scenario name or path, as given
    fixed: dict[str, Any]           # ``set``
    grid: dict[str, list]
    draws: int                      # ``random.n`` (1 without a random section: the grid alone)
    seed: int                       # ``random.seed`` (0 without one)
    vary: dict[str, dict]           # dotted path -> {distribution: arguments}
    source: str
    description: str = ''
    base_record: dict | None = None  # a base given as a Scenario (the sweeps), not a file

    @classmethod
    def of_scenario(cls, name: str, base: Scenario, *, fixed: Mapping[str, Any] | None = None,
                    grid: Mapping[str, list] | None = None) -> 'Campaign':
        """A grid campaign over an in-memory scenario (how the sweeps put their question)."""
        record = base.record()
        record.pop('source')
        fixed = {'seed': base.run_seed, **(fixed or {})}    # the base's draws, not the runs'
        return cls(name=name, base=base.name, fixed=fixed, grid=dict(grid or {}),
                   draws=1, seed=0, vary={}, source=f'{name} ({base.name})',
                   base_record=record)

    def scenarios(self) -> list[Scenario]:
        """The scenario of every run, in run order."""
        return [self.scenario(run) for run in self.runs()]

    @property
    def varied(self) -> list[str]:
        """The dotted paths that differ between runs: the grid's, then the random ones."""
        return [*self.grid, *self.vary]

    @property
    def size(self) -> int:
        """G grid cells x n draws."""
        return int(np.prod([len(values) for values in self.grid.values()], dtype=np.int64)
                   * self.draws)

    def fingerprint(self) -> str:
        """A hash of what decides the runs: the same file (or an equal one) gives the same."""
        spec = {'name': self.name, 'base': _base_record(self), 'set': self.fixed,
                'grid': self.grid, 'n': self.draws, 'seed': self.seed, 'vary': self.vary}
        text = json.dumps(spec, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def check_size(self) -> None:
        """Refuse (ConfigError, in a moment) a campaign whose runs would not fit in the memory
        free now (RUN_BYTES each, as ``sim`` refuses a run whose arrays would not), before
        any of them is drawn or expanded."""
        needed = self.size * RUN_BYTES
        free = available_memory()
        if free is not None and needed > free:
            key = 'random.n' if self.draws > 1 else 'grid'
            raise ConfigError(self.source, key, f'{self.size:,} runs take about '
                              f'{needed / 1e9:.3g} GB to expand and track; {free / 1e9:.3g} GB '
                              'of memory are free (split the campaign)')

    def runs(self) -> list[Run]:
        """Every run, grid cell by grid cell, the n draws within each."""
        self.check_size()
        base = _base_record(self)
        draws = self._draws()
        cells = list(itertools.product(*self.grid.values()))
        width_cell, width_draw = len(str(len(cells) - 1)), len(str(self.draws - 1))
        runs = []
        for c, cell in enumerate(cells):
            for d in range(self.draws):
                run_id = (f'c{c:0{width_cell}d}' if self.grid else '') + \
                    (f'r{d:0{width_draw}d}' if self.vary else '')
                values = {**dict(zip(self.grid, cell)),
                          **{path: draws[path][d] for path in self.vary}}
                runs.append(Run(run_id or 'run', values,
                                self._record(base, values, run_id or 'run')))
        return runs

    def scenario(self, run: Run) -> Scenario:
        """The run's scenario; a refused value names the campaign, the run and the key."""
        return parse_scenario(run.record, f'{self.source} run {run.run_id}')

    def _draws(self) -> dict[str, list]:
        """n draws of each random key, key by key from one generator of the campaign seed."""
        rng = np.random.default_rng(self.seed)
        out = {}
        for path, spec in self.vary.items():
            (kind, args), = spec.items()
            if kind == 'uniform':
                values = rng.uniform(args[0], args[1], self.draws)
            elif kind == 'normal':
                values = rng.normal(args[0], args[1], self.draws)
            elif kind == 'integers':
                values = rng.integers(args[0], args[1], self.draws, endpoint=True)
            else:
                values = [args[int(i)] for i in rng.integers(0, len(args), self.draws)]
            out[path] = [v.item() if isinstance(v, np.generic) else v for v in values]
        return out

    def _record(self, base: dict, values: dict, run_id: str) -> dict:
        record = copy.deepcopy(base)
        for path, value in {**self.fixed, **values}.items():
            _assign(record, path, value, base['control_rate'])
        record['name'] = f'{self.name}-{run_id}'
        if 'seed' not in self.fixed and 'seed' not in values:
            record['seed'] = run_seed(self.seed, run_id)
        return record


def run_seed(campaign_seed: int, run_id: str) -> int:
    """The scenario seed of one run: a hash of the campaign seed and the run id."""
    digest = hashlib.sha256(f'{campaign_seed}:{run_id}'.encode()).digest()
    return int.from_bytes(digest[:8], 'little') & MAX_SEED


def bundled_campaigns() -> list[str]:
    """Names of the campaigns shipped in ``msg_configs/campaigns``."""
    return bundled_names('campaigns')


def load_campaign(name_or_path: str) -> Campaign:
    """Load and validate a campaign file, by path or bundled name."""
    path = resolve_config_file(name_or_path, 'campaigns', 'campaign')
    return parse_campaign(load_yaml(path), str(path))


def parse_campaign(data: Mapping[str, Any], source: str) -> Campaign:
    """Validate a campaign mapping; every refusal is a ConfigError naming source and key."""
    for key in data:
        if key not in KEYS:
            raise ConfigError(source, str(key), f'unknown key (expected {", ".join(KEYS)})')
    for key in ('name', 'base'):
        if not isinstance(data.get(key), str) or not data[key].strip():
            raise ConfigError(source, key, f'expected a non-empty string, got {data.get(key)!r}')
    base = _resolve_base(data['base'], source)
    fixed = _paths(data.get('set'), source, 'set')
    grid = _paths(data.get('grid'), source, 'grid')
    for path, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(source, f'grid.{path}', f'expected a non-empty list of values, '
                              f'got {values!r}')
    random = data.get('random') or {}
    if not isinstance(random, Mapping):
        raise ConfigError(source, 'random', 'expected a mapping {n, seed, vary}')
    for key in random:
        if key not in RANDOM_KEYS:
            raise ConfigError(source, f'random.{key}', f'unknown key (expected '
                              f'{", ".join(RANDOM_KEYS)})')
    vary = {path: _distribution(spec, source, f'random.vary.{path}')
            for path, spec in _paths(random.get('vary'), source, 'random.vary').items()}
    draws = random.get('n', 1 if not vary else None)
    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 1:
        raise ConfigError(source, 'random.n', f'expected an integer >= 1, got {draws!r}')
    seed = random.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ConfigError(source, 'random.seed', f'must be an integer in [0, 2^63 - 1], '
                          f'got {seed!r}')
    clash = [path for path in grid if path in vary or path in fixed] + \
        [path for path in vary if path in fixed]
    if clash:
        raise ConfigError(source, clash[0], 'given more than once (set, grid and random '
                          'each name different keys)')
    description = data.get('description', '')
    campaign = Campaign(name=data['name'].strip(), base=base, fixed=fixed, grid=grid,
                        draws=draws, seed=seed, vary=vary, source=source,
                        description=str(description).strip())
    _check_paths(campaign)
    return campaign


def _resolve_base(base: str, source: str) -> str:
    """A relative path is taken from the campaign file's folder; a name is a bundled one."""
    path = Path(base)
    if path.suffix in ('.yaml', '.yml') and not path.is_absolute():
        beside = Path(source).parent / path
        if beside.exists():
            return str(beside)
    try:
        load_scenario(base)
    except ConfigError as exc:
        raise ConfigError(source, 'base', exc.reason or str(exc)) from None
    return base


def _paths(value: Any, source: str, key: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ConfigError(source, key, f'expected a mapping of dotted scenario keys, got '
                          f'{type(value).__name__}')
    for path in value:
        if not isinstance(path, str) or not path or '..' in path:
            raise ConfigError(source, f'{key}.{path}', 'expected a dotted scenario key, e.g. '
                              'faults.0.k')
    return dict(value)


def _distribution(spec: Any, source: str, key: str) -> dict:
    if not isinstance(spec, Mapping) or len(spec) != 1:
        raise ConfigError(source, key, f'expected one of {{{", ".join(DISTRIBUTIONS)}: '
                          f'arguments}}, got {spec!r}')
    (kind, args), = spec.items()
    if kind not in DISTRIBUTIONS:
        raise ConfigError(source, key, f'unknown distribution {kind!r} (expected '
                          f'{", ".join(DISTRIBUTIONS)})')
    if kind == 'choice':
        if not isinstance(args, list) or not args:
            raise ConfigError(source, f'{key}.choice', 'expected a non-empty list of values')
        return {kind: args}
    if not isinstance(args, list) or len(args) != 2:
        raise ConfigError(source, f'{key}.{kind}', f'expected [low, high] or [mean, std], '
                          f'got {args!r}')
    if kind == 'integers':
        low, high = args
        if any(isinstance(v, bool) or not isinstance(v, int) for v in args) or low > high:
            raise ConfigError(source, f'{key}.integers', f'expected integers [low, high] with '
                              f'low <= high (both included), got {args!r}')
        return {kind: [low, high]}
    first, second = (as_float(v, source, f'{key}.{kind}') for v in args)
    if kind == 'uniform' and not first < second:
        raise ConfigError(source, f'{key}.uniform', f'expected [low, high] with low < high, '
                          f'got {args!r}')
    if kind == 'normal' and not second > 0.0:
        raise ConfigError(source, f'{key}.normal', f'expected [mean, std] with std > 0, '
                          f'got {args!r}')
    return {kind: [first, second]}


def _base_record(campaign: Campaign) -> dict:
    if campaign.base_record is not None:
        return copy.deepcopy(campaign.base_record)
    record = load_scenario(campaign.base).record()
    record.pop('source')
    return record


def _check_paths(campaign: Campaign) -> None:
    """Every dotted path resolves in the base, and its values give valid scenarios, each
    alone: the set values, every grid value, and of each random key every choice, both ends
    of a range, the mean of a normal (a normal's tail is checked with its run)."""
    base = _base_record(campaign)
    probes = [('set', path, [value]) for path, value in campaign.fixed.items()]
    probes += [('grid', path, values) for path, values in campaign.grid.items()]
    for path, spec in campaign.vary.items():
        (kind, args), = spec.items()
        probes.append(('random.vary', path, args[:1] if kind == 'normal' else args))
    with_set = copy.deepcopy(base)      # grid and random values act on the set's scenario
    for section, path, values in probes[:len(campaign.fixed)]:
        try:
            _assign(with_set, path, values[0], base['control_rate'])
        except KeyError as exc:
            raise ConfigError(campaign.source, f'{section}.{path}', exc.args[0]) from None
    for section, path, values in probes:
        for value in values:
            record = copy.deepcopy(base if section == 'set' else with_set)
            try:
                _assign(record, path, value, base['control_rate'])
            except KeyError as exc:
                raise ConfigError(campaign.source, f'{section}.{path}', exc.args[0]) from None
            parse_scenario(record, f'{campaign.source} {section}.{path} = {value!r}')


# The scenario keys that name a plug-in ({name, params}): a new name comes with its defaults.
PLUGIN_KEYS = ('controller', 'estimator', 'state_estimator')
# Mappings a path may create where the base has none (they are optional scenario keys).
_OPTIONAL = {'plant', 'sensors', 'sensors.noise', 'sensors.bias', 'disturbance',
             'disturbance.gust', 'initial_state', 'reference', 'estimator', 'state_estimator'}


def _assign(record: dict, path: str, value: Any, rate: float) -> None:
    """Set ``path`` in the record (to a copy of ``value``: runs share no mutable value);
    KeyError (with the reason) when it does not resolve."""
    value = copy.deepcopy(value)
    if '.*' in path:        # every item of that list: a pair of faults at one drawn instant
        head, rest = path.split('.*', 1)
        for i in range(len(_list_at(record, head))):
            _assign(record, f'{head}.{i}{rest}', value, rate)
        return
    if path == SCALE:
        scale = as_float(value, 'campaign', SCALE)
        delays = record['delays']
        if isinstance(delays, str):             # 'table1' or 'none', as a scenario names them
            if delays not in NAMED_DELAYS:
                raise KeyError(f'cannot scale the delays {delays!r}')
            delays = NAMED_DELAYS[delays]
        record['delays'] = {state: round(delay * scale * rate) / rate
                            for state, delay in delays.items()}
        return
    if path in PLUGIN_KEYS or path.removesuffix('.name') in PLUGIN_KEYS:
        key = path.split('.')[0]      # a new name comes with its own defaults
        record[key] = value if path == key else {'name': value}
        return
    parts = path.split('.')
    target: Any = record
    for depth, part in enumerate(parts[:-1]):
        where = '.'.join(parts[:depth + 1])
        if isinstance(target, list):
            target = _index(target, part, where)
        elif part in target and target[part] is not None:
            target = target[part]
        elif where in _OPTIONAL or depth > 0:
            target[part] = {}
            target = target[part]
        else:
            raise KeyError(f'no {where!r} in the base scenario')
    last = parts[-1]
    if isinstance(target, list):
        target[_index_position(target, last, path)] = value
    elif isinstance(target, dict):
        target[last] = value
    else:
        raise KeyError(f'{".".join(parts[:-1])!r} is a value, not a mapping or list')


def _list_at(record: dict, path: str) -> list:
    """The list at ``path`` of the record; KeyError when there is none."""
    target: Any = record
    for depth, part in enumerate(path.split('.')):
        where = '.'.join(path.split('.')[:depth + 1])
        if isinstance(target, list):
            target = _index(target, part, where)
        elif isinstance(target, dict) and target.get(part) is not None:
            target = target[part]
        else:
            raise KeyError(f'no {where!r} in the base scenario')
    if not isinstance(target, list):
        raise KeyError(f'{path!r} is not a list (a * stands for each of its entries)')
    return target


def _index_position(items: list, part: str, where: str) -> int:
    if not part.isdigit() or int(part) >= len(items):
        raise KeyError(f'no {where!r} in the base scenario (it has {len(items)} entries; '
                       'indices count from 0)')
    return int(part)


def _index(items: list, part: str, where: str) -> Any:
    return items[_index_position(items, part, where)]
