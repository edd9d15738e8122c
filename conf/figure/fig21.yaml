# Beyond the paper — the largest Lyapunov exponent of System β over the kp–ki
# plane (kd at its default), with the linear stability boundary drawn over it.
defaults:
  - figure_schema
  - _self_

name: fig21
title: Largest Lyapunov exponent of System β over the $k_p$–$k_i$ plane
caption: >-
  Largest Lyapunov exponent λ_max/ω_n of System β from rest (k_d = 2e2 N·s/m,
  v_r = 10 mm/s): negative where the slipping equilibrium attracts, near zero
  on limit cycles, positive where the motion is chaotic; black: the linear
  stability boundary.
analysis: linear
plot: lyapmap
systems: [beta]
# 64 × 64 runs: horizon 450 (the exponent averaged past the default transient of 200) keeps
# the map to about a minute on two cores (an estimate). Measured on an 8 × 8 sample of this
# plane at horizon 400 with a transient of 100, not at these settings: the exponents differ from
# a horizon of 1000 by ≤ 0.006 in λ/ω_n (median 0.001)
solver:
  horizon_tn: 450.0
  max_steps: 5000000
# the plane of every panel; any other axis (e.g. one added by override) is a family
plane: [kp, ki]
axes:
  kp: {scale: log, start: 5.0e3, stop: 2.0e5, num: 64}
  ki: {scale: log, start: 1.0e5, stop: 3.0e7, num: 64}
panels:
  linear:
    title: linear analysis
    axes:
      kp: {scale: log, start: 5.0e3, stop: 2.0e5, num: 201}
      ki: {scale: log, start: 1.0e5, stop: 3.0e7, num: 201}
  lyapunov:
    title: largest Lyapunov exponent
    analysis: lyapunov
    chunk_points: 64     # one row per task
