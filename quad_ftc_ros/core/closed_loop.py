"""The whole loop in one process: plant, delay line, FT-SMC and faults, step by step.

It runs exactly the lockstep protocol of the ROS graph, for one scenario (``simulate``) or many
stepped together with numpy (``simulate_batch``): at t_k the true state goes through the
delay line, the controller answers with thrusts, the fault schedule scales them, and the plant
integrates [t_k, t_k+1] under that zero-order hold.
"""

from __future__ import annotations

import dataclasses
import mmap
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from quad_ftc_ros.core.delays import LockstepDelays
from quad_ftc_ros.core.faults import FaultBatch
from quad_ftc_ros.core.model import STATE_NAMES, STATE_SIZE
from quad_ftc_ros.core.params import CHANNELS, load_model_config, ModelConfig
from quad_ftc_ros.core.plant import Plant
from quad_ftc_ros.core.scenario import Scenario
from quad_ftc_ros.core.smc import Reference, SlidingModeController
from quad_ftc_ros.core.timebase import NS_PER_S
from quad_ftc_ros.core.xp import BATCH, SCALAR


# Every recorded signal and its width per step.
SIGNALS = {'state': STATE_SIZE, 'state_delayed': STATE_SIZE, 'effort': 4, 'thrust_cmd': 4,
           'thrust_applied': 4, 'fault_k': 4, 'surfaces': len(CHANNELS)}


@dataclasses.dataclass
class Result:
    """Every signal of a run, one row per control step k (stamp t_k)."""

    scenario: Scenario
    config: ModelConfig
    stamps_ns: np.ndarray       # (N,) int64
    state: np.ndarray           # (N, 12) true state at t_k, paper order
    state_delayed: np.ndarray   # (N, 12) what the controller saw at t_k
    effort: np.ndarray          # (N, 4) U1..U4 asked by the controller
    thrust_cmd: np.ndarray      # (N, 4) F1..F4 commanded (mixer output) [N]
    thrust_applied: np.ndarray  # (N, 4) k_i F_i reaching the rotors [N]
    fault_k: np.ndarray         # (N, 4) Delta(t_k)
    surfaces: np.ndarray        # (N, 6) S per channel, CHANNELS order
    final_state: np.ndarray     # (12,) state at t_N = duration

    @property
    def t(self) -> np.ndarray:
        """Time of each step [s]."""
        return self.stamps_ns / NS_PER_S

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays under the names ``--out`` saves them with."""
        return {
            't': self.t, 'stamp_ns': self.stamps_ns, 'state': self.state,
            'state_delayed': self.state_delayed, 'effort': self.effort,
            'thrust_cmd': self.thrust_cmd, 'thrust_applied': self.thrust_applied,
            'fault_k': self.fault_k, 'surfaces': self.surfaces,
            'final_state': self.final_state, 'state_names': np.array(STATE_NAMES),
            'surface_names': np.array(CHANNELS),
            'reference': self.scenario.reference.as_array(),
        }

    def save(self, path: Path) -> None:
        """Write every array to an ``.npz`` file."""
        np.savez_compressed(path, **self.arrays())


def simulate(scenario: Scenario, config: ModelConfig | None = None) -> Result:
    """Run ``scenario`` in process and return every signal."""
    config = load_model_config() if config is None else config
    stamps = scenario.stamps_ns()
    table = scenario.fault_schedule().effectiveness_table(stamps)
    rows, final_state = _run_loop(
        SCALAR, config, scenario.period_ns, scenario.steps, scenario.initial_state,
        scenario.delays, scenario.reference, table.__getitem__)
    return Result(scenario=scenario, config=config, stamps_ns=stamps, final_state=final_state,
                  **rows)


def simulate_batch(scenarios: Sequence[Scenario], config: ModelConfig | None = None, *,
                   signals: Sequence[str] = SIGNALS) -> list[Result]:
    """Run many scenarios stepped together with numpy: the same results as ``simulate`` each.

    They may differ in initial state, reference, faults and delays; they must share the
    duration and the control rate (one step advances every vehicle). Only ``signals`` are
    recorded (the others are None in the results): all of them take 368 bytes per vehicle and
    step, and recording is a third of the cost of a large batch. Each result's arrays are views
    into the batch's.
    """
    config = load_model_config() if config is None else config
    unknown = sorted(set(signals) - set(SIGNALS))
    if unknown:
        raise ValueError(f'batch: unknown signals {unknown}; known: {", ".join(SIGNALS)}')
    if not scenarios:
        return []
    first = scenarios[0]
    for scenario in scenarios[1:]:
        if (scenario.steps, scenario.period_ns) != (first.steps, first.period_ns):
            raise ValueError(
                f'batch: scenario {scenario.name!r} has {scenario.steps} steps of '
                f'{scenario.period_ns} ns, {first.name!r} {first.steps} of {first.period_ns} ns '
                '(a batch shares duration and control rate)')
    stamps = first.stamps_ns()
    reference = Reference(*(np.array(values) for values in
                            zip(*(s.reference.as_array() for s in scenarios))))
    faults = FaultBatch([s.fault_schedule() for s in scenarios])
    rows, final_state = _run_loop(
        BATCH, config, first.period_ns, first.steps,
        np.stack([s.initial_state for s in scenarios], axis=-1),
        np.stack([s.delays for s in scenarios], axis=-1), reference,
        lambda k: faults.effectiveness(int(stamps[k])), signals)
    return [Result(scenario=scenario, config=config, stamps_ns=stamps,
                   final_state=final_state[:, b].copy(),
                   **{name: None if values is None else values[..., b]
                      for name, values in rows.items()})
            for b, scenario in enumerate(scenarios)]


def _signal_array(shape: tuple[int, ...]) -> np.ndarray:
    """An empty float array; a large one in memory mapped up front (MAP_POPULATE), since
    faulting in a batch's hundreds of MB page by page costs ~10 % of its run."""
    nbytes = int(np.prod(shape)) * 8
    populate = getattr(mmap, 'MAP_POPULATE', None)
    if populate is None or nbytes < 1 << 24:
        return np.empty(shape)
    memory = mmap.mmap(-1, nbytes, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS | populate)
    return np.frombuffer(memory, dtype=float).reshape(shape)


def _run_loop(xp, config: ModelConfig, period_ns: int, steps: int, initial_state: np.ndarray,
              delays: np.ndarray, reference: Reference,
              effectiveness_at: Callable[[int], np.ndarray],
              signals: Sequence[str] = SIGNALS) -> tuple[dict, np.ndarray]:
    """The lockstep loop, for one vehicle (SCALAR) or a batch (BATCH, last axis B);
    ``effectiveness_at(k)`` is Delta at step k, (4,) or (4, B)."""
    dt = period_ns / NS_PER_S
    batch = initial_state.shape[1:]            # () or (B,)
    plant = Plant(config.vehicle, config.rotor, substeps=config.substeps,
                  initial_state=initial_state, xp=xp)
    delay = LockstepDelays(delays, period_ns)
    controller = SlidingModeController(config.vehicle, config.controller, xp)
    # (N, width) or (N, width, B): a step writes one contiguous block; a signal not kept is
    # written to a scratch row (row k * 0).
    rows = {name: _signal_array((steps if name in signals else 1, width) + batch)
            for name, width in SIGNALS.items()}
    keep = {name: int(name in signals) for name in SIGNALS}
    for k in range(steps):
        measured = delay.push_release(plant.state)
        output = controller.update(dt, measured, reference)
        effectiveness = effectiveness_at(k)
        applied = effectiveness * output.thrusts
        for name, value in (('state', plant.state), ('state_delayed', measured),
                            ('effort', output.efforts), ('thrust_cmd', output.thrusts),
                            ('thrust_applied', applied), ('fault_k', effectiveness),
                            ('surfaces', output.surfaces)):
            rows[name][k * keep[name]] = value
        plant.step(applied, dt)
    return ({name: values if keep[name] else None for name, values in rows.items()},
            plant.state.copy())
