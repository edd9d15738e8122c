# Fig. 28 (beyond the paper): the price of robustness. At each kp, the least worst-case margin over
# the uncertainty set (the `uncertainty` group) that kd and ki can reach — and, for System β, also the
# FI scalings υk, υc — against the bandwidth √(kp/mα). Bounds in figure.options.pareto.
defaults:
  - figure_schema
  - _self_

name: fig28
title: Bandwidth against worst-case margin over the uncertainty set
caption: >-
  The Pareto front of bandwidth √(k_p/m_α) against the least worst-case stability margin over the
  uncertainty set that the other design variables can reach at that k_p: k_d, k_i for System α and
  β, and with the FI stiffness and damping scalings υk, υc free as well for β. Filled: non-dominated.
  Star: the design optimum over every variable (make design's search at the same bounds), from which each
  front is continued; the front's best point is that design, refined.
analysis: pareto
plot: pareto
systems: [alpha, beta]
options:
  pareto:
    points: 16
    rounds: 3
