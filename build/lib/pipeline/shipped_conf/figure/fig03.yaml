# Fig. 3: the stable PD region (ki = 0) in the kp–kd plane at vr = 10 mm/s,
# System α and β side by side; the boundary (margin = 0) in red.
defaults:
  - figure_schema
  - _self_

name: fig03
title: Stable PD gains at $v_r$ = 10 mm/s
caption: >-
  Region of stable PD gain for System α and β at v_r = 10 mm/s; the red
  contour is the boundary of the stable domain.
analysis: linear
plot: region
systems: [alpha, beta]
# the plane of every panel; any other axis (e.g. one added by override) is a family
plane: [kp, kd]
axes:
  kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 241}
  kd: {scale: log, start: 1.0, stop: 1.0e4, num: 241}
fixed:
  ki: 0.0
