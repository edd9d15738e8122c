# Fig. 13: velocity-error trajectories ε̇ against tn = ωn·t for α and β:
# (1) default gains, (2) ki = 4.5e6, (3) ki = 1e5 with kd = 2e1, (4) kd = 1e3.
defaults:
  - figure_schema
  - _self_

name: fig13
title: Velocity-error trajectories for four sets of gains ($v_r$ = 10 mm/s)
caption: >-
  Velocity error against non-dimensional time for System α and β: (1) green
  solid, default gains (Eq. 17); (2) red dotted, k_i = 4.5e6; (3) blue
  dash-dot, k_i = 1e5 and k_d = 2e1; (4) black dashed, k_d = 1e3.
analysis: trajectories
# long enough for every case to reach its limit set (the tail test, `outcome`): the
# slowest, β (1), settles by t_n ≈ 450
solver:
  horizon_tn: 600.0
  samples: 12001
  tail: 0.25
plot: timeseries
systems: [alpha, beta]
panels:
  main:
    cases:
      - {label: "(1) default gains"}
      - {label: "(2) $k_i$ = 4.5e6", ki: 4.5e6}
      - {label: "(3) $k_i$ = 1e5, $k_d$ = 2e1", ki: 1.0e5, kd: 20.0}
      - {label: "(4) $k_d$ = 1e3", kd: 1000.0}
