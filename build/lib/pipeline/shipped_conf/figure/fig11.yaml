# Fig. 11: System β; the υt–υb boundary for families of ki and of υc. Red: the
# default (the boundary of Fig. 10's mass plane).
defaults:
  - figure_schema
  - _self_

name: fig11
title: System β mass-scaling boundary against $k_i$ and the FI damping
caption: >-
  Evolution of the boundary of the stable υt–υb range with ki and υc; red:
  the default parameters (as in Fig. 10).
analysis: linear
plot: families
systems: [beta]
# the plane of every panel; any other axis (e.g. one added by override) is a family
plane: [ut, ub]
axes:
  ut: {scale: log, start: 0.1, stop: 10.0, num: 161}
  ub: {scale: log, start: 0.1, stop: 10.0, num: 161}
panels:
  ki:
    title: integral gain $k_i$
    axes:
      ki: {points: [1.0e4, 1.0e5, 3.0e5, 1.0e6, 2.0e6]}
  uc:
    title: FI damping $\upsilon_c$
    axes:
      uc: {points: [0.5, 1.0, 2.0, 5.0, 10.0, 30.0]}
