# Beyond the paper — Poincaré sections (ε̇ = 0, upwards) of System β: the
# chaotic case of Fig. 15 (3) against the limit cycle of Fig. 15 (4).
defaults:
  - figure_schema
  - _self_

name: fig20
title: Poincaré sections of System β ($\dot\varepsilon$ = 0, upward crossings)
caption: >-
  Poincaré sections of System β at ε̇ = 0 (upward crossings) after the
  transient: the chaotic case of Fig. 15 (3), k_i = 8e6, fills a folded set;
  the limit cycle of Fig. 15 (4), k_i = 1e7, returns to a single point.
analysis: poincare
plot: section
systems: [beta]
solver:
  horizon_tn: 20000.0
  samples: 2000001
  tail: 0.95
  max_steps: 20000000
panels:
  chaos:
    title: (3) $k_i$ = 8e6, chaotic
    cases: [{label: "(3)", ki: 8.0e6}]
  cycle:
    title: (4) $k_i$ = 1e7, limit cycle
    cases: [{label: "(4)", ki: 1.0e7}]
