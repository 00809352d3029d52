name: survivability
description: >
  The fault envelope against the delayed feedback: one loss-of-effectiveness fault from
  t = 2 s on each rotor, its k on a grid, every Table I delay scaled from 0 (no delay) to twice
  Table I, flown by each built-in law. The survivability map: where each law stops tracking.
base: paper_fig4_dsf
grid:
  controller.name: [ftsmc, aftsmc, lqr]
  faults.0.rotor: [1, 2, 3, 4]
  faults.0.k: [1.0, 0.9, 0.8, 0.75, 0.7, 0.68, 0.66, 0.64, 0.62, 0.6]
  delays.scale: [0.0, 0.5, 1.0, 1.5, 2.0]
