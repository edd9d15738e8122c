# Fig. 15: phase portraits with the limit cycle (or chaotic attractor) in red:
# (1) α, ki = 1e6, kp = 6.5e5, kd = 2e1; (2) β, same gains; (3) β, ki = 8e6
# (chaotic); (4) β bearing states εb, ki = 1e7.
defaults:
  - figure_schema
  - _self_

name: fig15
title: Phase portraits, limit cycles and a chaotic attractor
caption: >-
  Phase portraits with the limit cycles (or chaotic behaviour) in red: (1)
  System α, k_i = 1e6, k_p = 6.5e5, k_d = 2e1; (2) System β, the same gains;
  (3) System β, k_i = 8e6, k_p = 2e4, k_d = 2e2 (chaotic); (4) System β,
  bearing states, k_i = 1e7, k_p = 2e4, k_d = 2e2.
analysis: trajectories
plot: phase
# long enough for the limit set (the tail test, `outcome`): the cycles of (1) and (2)
# drift in mean ε on a time scale of ~5 s (t_n ≈ 3000) before they close
solver:
  horizon_tn: 6000.0
  samples: 60001
  tail: 0.1
  tail_samples: 12000    # 20 per t_n over the tail, for its metrics and the tail test
panels:
  p1:
    title: (1) System α
    systems: [alpha]
    cases: [{label: "(1)", ki: 1.0e6, kp: 6.5e5, kd: 20.0}]
  p2:
    title: (2) System β
    systems: [beta]
    cases: [{label: "(2)", ki: 1.0e6, kp: 6.5e5, kd: 20.0}]
  p3:
    title: (3) System β, chaotic
    systems: [beta]
    cases: [{label: "(3)", ki: 8.0e6}]
  p4:
    title: (4) System β, bearing
    systems: [beta]
    show: [eps_b, deps_b]
    cases: [{label: "(4)", ki: 1.0e7}]
