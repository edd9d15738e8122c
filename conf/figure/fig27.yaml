# Fig. 27 (beyond the paper): the gains stable for every member of an uncertainty set (the `uncertainty`
# group: identified friction with its 95 % intervals, vr 2–50 mm/s, by default) against the gains stable
# at the nominal parameters; kp–kd under PD (Fig. 3's plane) and kp–ki under PID (Fig. 5's), α and β.
defaults:
  - figure_schema
  - _self_

name: fig27
title: Robust against nominal stable gains
caption: >-
  Light: stable at the nominal parameters (Table 1, v_r = 10 mm/s); dark: stable for every member of the
  uncertainty set (worst-case max Re λ < 0 over the box, global-then-local search). Dashed: the nominal
  boundary; red: the robust boundary, both refined by bisection on the model.
analysis: robust
plot: robust
systems: [alpha, beta]
boundary_rtol: 1.0e-4
panels:
  kp_kd:
    plane: [kp, kd]
    title: $k_p$–$k_d$ (PD)
    fixed: {ki: 0.0}
    axes:
      kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 41}
      kd: {scale: log, start: 1.0, stop: 1.0e4, num: 41}
  kp_ki:
    plane: [kp, ki]
    title: $k_p$–$k_i$ (PID)
    axes:
      kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 41}
      ki: {scale: log, start: 1.0e3, stop: 1.0e9, num: 41}
