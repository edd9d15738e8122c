# Fig. 27 (beyond the paper): the gains stable for every member of an uncertainty set (the `uncertainty`
# group: identified friction with its 95 % intervals, vr 2–50 mm/s, by default) against the gains stable
# at the nominal parameters; kp–kd under PD (Fig. 3's plane) and kp–ki under PID (Fig. 5's), α on the
# paper's ranges, β zoomed onto its (small) stable region.
defaults:
  - figure_schema
  - _self_

name: fig27
title: Robust against nominal stable gains (identified friction, $v_r$ = 2–50 mm/s)
caption: >-
  Light: stable at the nominal parameters (Table 1, v_r = 10 mm/s); dark: stable for every member of the
  uncertainty set (worst-case max Re λ < 0 over the box of the identified friction's 95 % intervals and
  v_r = 2–50 mm/s, by a global-then-local search). Dashed: the nominal boundary; red: the robust
  boundary, both refined by bisection on the model. Left System α on the paper's ranges, right System β
  zoomed onto its stable region; top k_p–k_d under PD, bottom k_p–k_i under PID at k_d = 200 N·s/m.
analysis: robust
plot: robust
systems: [alpha, beta]
boundary_rtol: 1.0e-4
panels:
  pd_alpha:
    plane: [kp, kd]
    systems: [alpha]
    title: System α, PD ($k_i$ = 0)
    fixed: {ki: 0.0}
    axes:
      kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 41}
      kd: {scale: log, start: 1.0, stop: 1.0e4, num: 41}
  pd_beta:
    plane: [kp, kd]
    systems: [beta]
    title: System β, PD ($k_i$ = 0)
    fixed: {ki: 0.0}
    axes:
      kp: {scale: log, start: 1.0e4, stop: 1.0e5, num: 41}
      kd: {scale: log, start: 80.0, stop: 600.0, num: 41}
  pid_alpha:
    plane: [kp, ki]
    systems: [alpha]
    title: System α, PID ($k_d$ = 200 N·s/m)
    axes:
      kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 41}
      ki: {scale: log, start: 1.0e3, stop: 1.0e9, num: 41}
  pid_beta:
    plane: [kp, ki]
    systems: [beta]
    title: System β, PID ($k_d$ = 200 N·s/m)
    axes:
      kp: {scale: log, start: 1.0e4, stop: 1.0e5, num: 41}
      ki: {scale: log, start: 1.0e3, stop: 4.0e6, num: 41}
