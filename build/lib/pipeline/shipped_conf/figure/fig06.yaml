# Fig. 6: the PID kp–kd boundary for a family of integral gains (ki = 0 is PD);
# red at the default ki = 1e6.
defaults:
  - figure_schema
  - _self_

name: fig06
title: Stability boundary in the $k_p$–$k_d$ plane against $k_i$
caption: >-
  Evolution of the boundary of the stable kp–kd domain with ki for both
  systems; red: the default ki = 1e6 N/(m·s).
analysis: linear
plot: families
systems: [alpha, beta]
# the plane of every panel; any other axis (e.g. one added by override) is a family
plane: [kp, kd]
axes:
  ki: {points: [0.0, 1.0e5, 1.0e6, 2.0e6, 3.0e6, 5.0e6]}
  kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 161}
  kd: {scale: log, start: 1.0, stop: 1.0e4, num: 161}
