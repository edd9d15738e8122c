# Beyond the paper — coexisting attractors of System β over the kp–kd plane (ki = 1e6) at vr = 2 mm/s,
# zoomed on the low-kd edge of the stable region: every grid point is run from rest (the paper's
# start), from near the slipping equilibrium and from a large kick, and marked where the end states
# differ; the stability boundary is drawn over the map, coloured by the sign of l1 (its Hopf criticality).
#
# Why this plane: at v_r = 10 mm/s no coexistence was found on the stable side of the boundary in the
# kp–ki, kd–ki or kp–kd planes (edge points of 60 × 60 grids, 6 initial states, runs to 20000 t_n:
# every run next to the boundary decays to the equilibrium). Deeper in the Stribeck range
# (v_r = 2–5 mm/s, v_s = 16.7 mm/s) a hunting cycle coexists with the linearly stable equilibrium in a
# thin band along the low-kd boundary: at v_r = 2 mm/s about 1.6 % in kd at kp ≈ 8e4 (0.05–0.6 % at
# other kp, and at 3–5 mm/s), with |ε̇| amplitude ≈ 0.4 v_r. This window resolves that band.
# Cost: 30 × 30 points × 3 initial states to 20000 t_n (the margin next to the boundary is ≈ −0.01 to
# −0.05 1/s, so a decaying run needs ≈ 10⁴ t_n to fall below the settle threshold), tail the last
# 20 %: 1 min 23 s on 2 workers (`time .venv/bin/python -m pipeline.compute figure=fig25`).
defaults:
  - figure_schema
  - _self_

name: fig25
title: Coexisting attractors over the $k_p$–$k_d$ plane
caption: >-
  System β at k_i = 1e6 N/(m·s), v_r = 2 mm/s, each grid point simulated from rest, from near the
  slipping equilibrium and from a large velocity kick (5 v_r). Colour: the number of distinct end
  states (settled on the equilibrium, or oscillations of different amplitude); squares: coexisting
  where the equilibrium is linearly stable (hatched), so the linear map is optimistic there. The
  stability boundary is the continued Hopf curve: blue where it is supercritical (l1 < 0), red where
  subcritical (l1 > 0), the generalized Hopf points (l1 = 0) starred. Right: the largest tail amplitude of ε̇ among the three runs. The
  default gains (k_p = 2e4, k_d = 2e2) lie outside this window.
analysis: linear
plot: coexistence
systems: [beta]
fixed:
  vr: 0.002
solver:
  horizon_tn: 20000.0
  tail: 0.2
  tail_samples: 8000
  max_steps: 20000000
options:
  coexistence:                  # the defaults of pipeline.analyses.coexistence.Settings, stated
    initial:
      - {label: rest, start: rest}                            # the paper's start (Section 5)
      - {label: near, start: equilibrium, perturb: 1.0e-3}    # x_eq + 1e-3 of every natural state size
      - {label: kick, start: equilibrium, kick: 5.0}          # x_eq with ε̇, ε̇_b raised by 5 v_r
    settle: 1.0e-2              # amp ε̇ < 1e-2 |v_r|: settled on the equilibrium
    rtol: 0.25                  # oscillations whose amp ε̇ differ by more than 25 % are distinct
    drift: 0.05                 # amp ε̇ changing by > 5 % between the halves of the tail: transient
plane: [kp, kd]
axes:
  kp: {scale: log, start: 6.0e4, stop: 1.2e5, num: 30}
  kd: {scale: lin, start: 39.5, stop: 45.5, num: 30}
panels:
  # the boundary: the linear grid seeds the Hopf curve, continued with l1 along it (analysis hopf, Fig. 22)
  hopf:
    title: linear analysis and Hopf criticality
    analysis: hopf
    axes:
      kp: {scale: log, start: 6.0e4, stop: 1.2e5, num: 201}
      kd: {scale: lin, start: 39.5, stop: 45.5, num: 201}
  coexistence:
    title: end states from three initial states
    analysis: coexistence
    chunk_points: 30
