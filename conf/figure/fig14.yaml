# Fig. 14: System β velocity-error trajectories for design scalings:
# υk = 0.1; υk = 10; υk = 0.1 with υc = 100; υk = 3 with υc = 0.25 —
# and υb = 2; υt = 2; υb = 0.5; υt = 0.5.
defaults:
  - figure_schema
  - _self_

name: fig14
title: System β velocity-error trajectories for design scalings
caption: >-
  Velocity error of System β (v_r = 10 mm/s) for scalings of the FI and the
  masses: υk & υc — (1) υk = 0.1, (2) υk = 10, (3) υk = 0.1 and υc = 100,
  (4) υk = 3 and υc = 0.25; υt & υb — (1) υb = 2, (2) υt = 2, (3) υb = 0.5,
  (4) υt = 0.5.
analysis: trajectories
# long enough for every case to reach its limit set (the tail test, `outcome`): υb = 2
# grows at only 0.065 1/s and reaches its cycle after t_n ≈ 10^4; drawn on a time axis
# linear to t_n = 100 and logarithmic beyond
solver:
  horizon_tn: 20000.0
  samples: 60001
  tail: 0.05
  tail_samples: 20000    # 20 per t_n over the tail, for its metrics and the tail test
  max_steps: 2000000     # the stick-slip cases take ~1e6 steps to t_n = 2e4
plot: timeseries
systems: [beta]
panels:
  fi:
    title: FI stiffness and damping
    cases:
      - {label: "(1) $\\upsilon_k$ = 0.1", uk: 0.1}
      - {label: "(2) $\\upsilon_k$ = 10", uk: 10.0}
      - {label: "(3) $\\upsilon_k$ = 0.1, $\\upsilon_c$ = 100", uk: 0.1, uc: 100.0}
      - {label: "(4) $\\upsilon_k$ = 3, $\\upsilon_c$ = 0.25", uk: 3.0, uc: 0.25}
  masses:
    title: table and bearing masses
    cases:
      - {label: "(1) $\\upsilon_b$ = 2", ub: 2.0}
      - {label: "(2) $\\upsilon_t$ = 2", ut: 2.0}
      - {label: "(3) $\\upsilon_b$ = 0.5", ub: 0.5}
      - {label: "(4) $\\upsilon_t$ = 0.5", ut: 0.5}
