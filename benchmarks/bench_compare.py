"""What `quad-ftc compare --estimators ekf mm` costs over the paper's four scenarios (the
workbench's target: at most 30 s on a 2-core machine), and where the time goes: each
estimator's flights against the oracle's, measured in one run on this machine.

Run: python benchmarks/bench_compare.py   (prints figures; asserts nothing)
"""

from __future__ import annotations

import time

from quad_ftc_ros.campaigns.estimators import compare_fault_estimators, FAULT_SCENARIOS
from quad_ftc_ros.reports.tables import COST_HEADER, cost_rows, render_table

TARGET = 30.0      # [s] the issue's, on a 2-core machine


def main() -> None:
    began = time.perf_counter()
    comparison = compare_fault_estimators(['ekf', 'mm'], FAULT_SCENARIOS)
    took = time.perf_counter() - began
    print(f'compare --estimators ekf mm over {", ".join(FAULT_SCENARIOS)}: {took:.1f} s '
          f'in process (target {TARGET:g} s: {took / TARGET:.2f} of it)')
    print(render_table(COST_HEADER, cost_rows(comparison.costs)))
    for cost in comparison.costs:
        print(f'  {cost.estimator}: {cost.seconds:.1f} s of flights '
              f'({cost.seconds / took:.0%} of the comparison)')


if __name__ == '__main__':
    main()
