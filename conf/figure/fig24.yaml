# Beyond the paper — orbit diagram of System β along ki (kp = 2e4, kd = 2e2, the defaults): the
# Poincaré section ε = 0 (upwards) records ε̇ after the transient, with the largest Lyapunov exponent
# beneath it on the same axis and the linear (Hopf) stability limit from a margin panel along ki.
#
# Cost: 401 k_i values, both panels 2 min 50 s on 2 workers of a loaded 2-core machine
# (`time .venv/bin/python -m pipeline.compute figure=fig24`; a Lyapunov run costs ≈ 0.5 s, a section
# run ≈ 0.1 s). Choices: horizon 4000 t_n (≈ 500 periods of the cycle, ω_n = 141 rad/s, period ≈ 8 t_n),
# the first 1000 t_n left out as the transient in both panels. With a shorter transient the points
# next to the Hopf ki and to the period doublings (critical slowing down) still drift; 1000 t_n
# leaves period-1 sections within 5e-7 m/s (5e-5 v_r) of one point and a 3000 t_n tail
# gives ≈ 375 crossings, enough to tell period 1, 2, 4 from the chaotic band (hundreds of distinct
# values) and λ_max/ω_n ≈ 0.05 (chaos) from |λ_max/ω_n| < 1e-3 (cycles). Samples every 0.02 t_n: the
# linear interpolation of a crossing is then accurate to ~1e-7 m/s.
defaults:
  - figure_schema
  - _self_

name: fig24
title: Orbit diagram along $k_i$, with the largest Lyapunov exponent
caption: >-
  System β at k_p = 2e4 N/m, k_d = 2e2 N·s/m, v_r = 10 mm/s, from rest, along k_i. Top: ε̇ where
  ε crosses 0 upwards (Poincaré section), after a transient of 1000 t_n — one branch on a period-1
  limit cycle, two after a period doubling, a band where the motion is chaotic. Bottom: the largest
  Lyapunov exponent λ_max/ω_n on the same axis (zero on limit cycles, positive where chaotic,
  negative where the equilibrium attracts). Dashed: the linear stability limit (Hopf) of the slipping
  equilibrium.
analysis: poincare
plot: orbit
systems: [beta]
solver:
  horizon_tn: 4000.0
  tail: 0.75                    # the section's transient: the first 1000 t_n
  samples: 200001               # a sample every 0.02 t_n over the horizon
  lyapunov_transient_tn: 1000.0
  poincare_points: 600
  max_steps: 5000000
options:
  poincare: {section: eps}
axes:
  ki: {scale: log, start: 1.0e6, stop: 1.0e7, num: 401}
panels:
  orbit:
    title: Poincaré section ε = 0 (upwards)
    chunk_points: 8
  lyapunov:
    title: largest Lyapunov exponent
    analysis: lyapunov
    chunk_points: 8
  linear:
    title: linear analysis
    analysis: linear
    axes:
      ki: {scale: log, start: 1.0e6, stop: 1.0e7, num: 4001}
