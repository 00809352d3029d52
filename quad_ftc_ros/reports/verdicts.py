"""The verdict words of docs/REPRODUCTION.md, each a function of the numbers its sentence states
(so each can be fed numbers on both sides of it). The sections put the numbers around them."""

from __future__ import annotations

import math
from typing import Mapping, Sequence


def tracking_claim(settle: float, final_errors: Sequence[float], limit: float) -> str:
    """Claim 1: tracking holds under the fault when x and y settle and end within ``limit``."""
    holds = math.isfinite(settle) and max(final_errors) < limit
    return 'Holds' if holds else 'Does not hold'


def delay_claim(cost_table_i: float, cost_doubled: float, harmless_up_to: float) -> str:
    """Claim 2: delays degrade the law. Beyond Table I when twice its delays cost more; for
    every delay unless some plain latency (``harmless_up_to`` > 0 s) costs nothing."""
    beyond = 'Holds' if cost_doubled > cost_table_i else 'Does not hold'
    every = 'not for every delay' if harmless_up_to > 0 else 'and for any delay'
    return f'{beyond} for delays beyond Table I; {every}'


def dsf_claim(cost_dsf: float, cost_plain: float, settle_dsf: float, settle_plain: float,
              overshoot_dsf: float, overshoot_plain: float, tilt_dsf: float,
              tilt_plain: float) -> str:
    """Claim 3: the Table I delays improve the transient (lower J and faster settling), and
    what is paid for it (a higher overshoot or tilt)."""
    better = cost_dsf < cost_plain and settle_dsf < settle_plain
    paid = [what for what, higher in (('overshoot', overshoot_dsf > overshoot_plain),
                                      ('tilt', tilt_dsf > tilt_plain)) if higher]
    price = (f', at a price in {" and ".join(paid)}' if paid else
             ', at no price in overshoot or tilt')
    return f'{"Holds" if better else "Does not hold"} for settling time and ITAE{price}'


def band_claim(found: tuple[float, float], grid: Sequence[float]) -> str:
    """How far a tracking range around 0 reaches over its grid: the whole grid, a band of it,
    or none (the nominal plant itself does not track: nan)."""
    if not all(math.isfinite(v) for v in found):
        return 'none'
    return 'the whole grid' if tuple(found) == (grid[0], grid[-1]) else 'a band'


def model_error_claim(mass: tuple[float, float], inertia: tuple[float, float],
                      mass_grid: Sequence[float], inertia_grid: Sequence[float]) -> str:
    """The robustness claim on the healthy plant, from its tracked ranges of mass and inertia
    errors."""
    over_mass, over_inertia = band_claim(mass, mass_grid), band_claim(inertia, inertia_grid)
    if 'none' in (over_mass, over_inertia):
        return 'Does not hold: the nominal plant does not track'
    return f'Holds over {over_inertia} of inertia errors and {over_mass} of mass errors'


def share_claim(wins: int, total: int) -> str:
    """A claim judged cell by cell: every cell, some, or none."""
    return 'Holds' if wins == total else 'Holds only in part' if wins else 'Does not hold'


def active_wins_transient(dip: tuple[float, float], recovery: tuple[float, float],
                          peak: tuple[float, float]) -> bool:
    """Active (first) against passive (second) on one fault: the active law wins the transient
    only with the smaller altitude dip, the faster recovery and the lower attitude peak."""
    return dip[0] < dip[1] and recovery[0] < recovery[1] and peak[0] < peak[1]


def transient_words(active_won: bool) -> str:
    return 'the active law wins the fault transient' if active_won else \
        'no clear win on the fault transient'


def envelope_change(active: Mapping[int, float], passive: Mapping[int, float]) -> str:
    """How the active law's fault envelope differs from the passive law's, rotor by rotor."""
    wider = [r for r in passive if active[r] < passive[r] - 1e-9]
    narrower = [r for r in passive if active[r] > passive[r] + 1e-9]
    if wider and not narrower:
        return f'widens it on rotor(s) {", ".join(map(str, wider))}'
    if narrower and not wider:
        return f'narrows it on rotor(s) {", ".join(map(str, narrower))}'
    return 'leaves it where it was' if not wider else 'changes it both ways'


def what_knowing_buys(transient_won: bool, wider_envelope: bool) -> str:
    """What knowing the fault buys, from the transient and the envelope."""
    buys = [what for what, bought in (('transients', transient_won),
                                      ('survivable faults', wider_envelope)) if bought]
    if not buys:
        return 'neither transients nor survivable faults'
    return ' and '.join(buys) + ('' if wider_envelope else ', not survivable faults')


def still_tracks(tracks: bool, tracked_before: bool) -> str:
    """Whether a law under a condition tracks (the tracking criterion), against whether it
    tracked without it."""
    if tracks:
        return 'it still tracks' if tracked_before else 'it tracks'
    return 'it no longer tracks' if tracked_before else 'it does not track either'


def nees_reading(nees: float, band: tuple[float, float]) -> str:
    """What a mean NEES says of a filter's σ against its 95 % band."""
    if nees < band[0]:
        return (f'below its 95 % band ({band[0]:.2f}-{band[1]:.2f}): the filter is '
                'conservative, its σ larger than its errors')
    if nees > band[1]:
        return (f'above its 95 % band ({band[0]:.2f}-{band[1]:.2f}): the filter is '
                'overconfident, its errors larger than its σ')
    return f'inside its 95 % band ({band[0]:.2f}-{band[1]:.2f}): the filter is consistent'


def weakest_rotor_holders(lowest_k: Mapping[str, float]) -> list[str]:
    """The laws that track the weakest rotor (the smallest k at which every rotor tracks)."""
    weakest = min(lowest_k.values())
    return [name for name, k in lowest_k.items() if k == weakest]
