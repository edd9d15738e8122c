# Fig. 12: the PID region in the kp–kd plane (default ki) from linear analysis,
# beside the steady-state oscillation amplitude of the tracking error from
# simulating every grid point; the analytic boundary drawn over the map.
defaults:
  - figure_schema
  - _self_

name: fig12
title: Linear stability region against the simulated oscillation amplitude
caption: >-
  The analytical stability region of the PID gains (k_i = 1e6 N/(m·s)) and the
  steady-state oscillation amplitude of ε from nonlinear simulation of every
  grid point, each run until it settled, reached a steady oscillation or used a
  horizon long against its slowest linear mode (right: which); the red line is the
  analytic boundary.
analysis: linear
plot: simmap
systems: [alpha, beta]
# the plane of every panel; any other axis (e.g. one added by override) is a family
plane: [kp, kd]
# the map: 96 × 96 runs per system, each to its end state (settled, a steady oscillation, or
# its horizon: 10 e-folds of its slowest linear mode, within t_n 300–20000; `outcome`)
axes:
  kp: {scale: log, start: 3.0e3, stop: 3.0e6, num: 96}
  kd: {scale: log, start: 10.0, stop: 1.0e4, num: 96}
panels:
  linear:
    title: linear analysis
    axes:
      kp: {scale: log, start: 3.0e3, stop: 3.0e6, num: 241}
      kd: {scale: log, start: 10.0, stop: 1.0e4, num: 241}
  map:
    title: simulated tail amplitude of ε
    analysis: map
    chunk_points: 96     # one row of the map per task: trajectories are costly
