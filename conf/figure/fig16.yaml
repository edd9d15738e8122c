# Fig. 16: the limit cycles of Fig. 15 (1) and (2) over time, α and β overlaid.
defaults:
  - figure_schema
  - _self_

name: fig16
title: The limit cycles of Fig. 15 (1) and (2) over time
caption: >-
  Comparison of the limit-cycle time trajectories (k_i = 1e6, k_p = 6.5e5,
  k_d = 2e1): blue dotted, System α; red solid, System β.
analysis: trajectories
plot: cycles
# long enough for the limit set (the tail test, `outcome`): the cycles of (1) and (2)
# drift in mean ε on a time scale of ~5 s (t_n ≈ 3000) before they close
solver:
  horizon_tn: 6000.0
  samples: 60001
  tail: 0.1
  tail_samples: 12000    # 20 per t_n over the tail, for its metrics and the tail test
panels:
  alpha:
    systems: [alpha]
    cases: [{label: "System α", ki: 1.0e6, kp: 6.5e5, kd: 20.0}]
  beta:
    systems: [beta]
    cases: [{label: "System β", ki: 1.0e6, kp: 6.5e5, kd: 20.0}]
