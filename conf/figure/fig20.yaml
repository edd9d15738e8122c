# Beyond the paper — Poincaré sections (ε̇ = 0, upwards) of System β: the
# chaotic case of Fig. 15 (3) against the limit cycle of Fig. 15 (4); beside them
# the largest Lyapunov exponent of both cases with its standard error, from several
# initial states (the report's "chaotic": λ_max > 3 standard errors and a section
# that is not a finite set of points).
defaults:
  - figure_schema
  - _self_

name: fig20
title: Poincaré sections of System β ($\dot\varepsilon$ = 0, upward crossings)
caption: >-
  Poincaré sections of System β at ε̇ = 0 (upward crossings) after the
  transient: the chaotic case of Fig. 15 (3), k_i = 8e6, fills a folded set;
  the limit cycle of Fig. 15 (4), k_i = 1e7, returns to a single point. Titles:
  the largest Lyapunov exponent ± its standard error (4 initial states, 20
  blocks each, after the sections' transient).
analysis: poincare
plot: section
systems: [beta]
solver:
  horizon_tn: 20000.0
  samples: 2000001
  tail: 0.95
  max_steps: 20000000
  lyapunov_transient_tn: ${mul:${figure.solver.horizon_tn},0.05}   # the sections' transient, 1 − tail
options:
  lyapunov: {starts: 4, perturbation: 0.1}
panels:
  chaos:
    title: (3) $k_i$ = 8e6, chaotic
    cases: [{label: "(3)", ki: 8.0e6}]
  cycle:
    title: (4) $k_i$ = 1e7, limit cycle
    cases: [{label: "(4)", ki: 1.0e7}]
  lyapunov:
    title: largest Lyapunov exponent
    analysis: lyapunov
    chunk_points: 1
    cases: [{label: "(3)", ki: 8.0e6}, {label: "(4)", ki: 1.0e7}]
