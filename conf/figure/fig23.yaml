# Beyond the paper — limit-cycle branches of System β by shooting continuation
# (fistage.cycles): (a) along ki at Fig. 15 (3)'s other gains (kp = 2e4, kd = 2e2),
# from the Hopf point at ki ≈ 1.63e6 toward 1e7, with the period-doubling cascade
# (three levels: periods 2, 4, 8) toward the chaos of Fig. 15 (3); (b) along kd under PD (ki = 0, kp = 2e4, Fig. 3's
# β boundary), from the Hopf point at the lower end of the stable kd range.
defaults:
  - figure_schema
  - _self_

name: fig23
title: Limit-cycle branches of System β (shooting continuation, Floquet multipliers)
caption: >-
  Limit-cycle branches of System β continued from the Hopf points of the slipping
  equilibrium by single shooting (RODAS4 with its variational equations for the
  monodromy matrix): amplitude of the velocity error ε̇ (top) and the largest
  nontrivial Floquet multiplier modulus (bottom) against the continued gain; stable
  cycles solid, unstable dashed, the period-doubled branches in other colours by
  period (2, 4, 8: the cascade, each level switched onto at its parent's first
  loss of stability whose doubled branch doubles again; a doubled branch that does
  not, such as the period-2 bubble of the grazing region, is drawn in its period's
  colour but is not a level). Marked: Hopf (H), onset of
  sticking (S: the orbit first reaches v = 0), period doubling (PD), fold (F),
  torus (NS); the insets enlarge the crowded windows (the grazing region just past
  the onset of sticking, and the cascade), the box lists the cascade's period
  doublings and the ratios of successive intervals between them. (a) along k_i at
  k_p = 2e4, k_d = 2e2 (Fig. 15 (3) is chaotic at k_i = 8e6); (b) along k_d under
  PD control (k_i = 0, k_p = 2e4).
analysis: cycles
plot: branches
systems: [beta]
continuation:
  rtol: 1.0e-10
  atol: 1.0e-10
  max_points: 160
  samples: 2000      # orbit samples per period (amplitudes, minimum sliding speed)
panels:
  a:
    title: (a) along $k_i$, $k_p$ = 2e4, $k_d$ = 2e2
    continuation:
      parameter: ki
      start: 1.0e6
      stop: 1.0e7
      scale: log
      doublings: 3
    # the grazing region just past the onset of sticking, and the cascade
    zoom:
      - {window: [1.795e6, 1.895e6], at: [0.30, 0.05, 0.30, 0.36]}
      - {window: [6.3e6, 6.95e6], at: [0.67, 0.05, 0.31, 0.36]}
  b:
    title: (b) along $k_d$, PD ($k_i$ = 0), $k_p$ = 2e4
    fixed: {ki: 0.0}
    continuation:
      parameter: kd
      start: 200.0
      stop: 20.0
      scale: log
    zoom:
      - {window: [96.5, 99.6], at: [0.06, 0.24, 0.42, 0.42]}
