# Fig. 4: the PD (ki = 0) boundary in the kp–kd plane for a family of reference
# velocities; red at the configured vr (10 mm/s), black at vs/√2 ≈ 11.8 mm/s,
# where Eq. 35 puts the worst case when σ0 is large.
defaults:
  - figure_schema
  - _self_

name: fig04
title: PD stability boundary against the reference velocity
caption: >-
  Evolution of the boundary of the stable PD gain domain with v_r for both
  systems; red: v_r = 10 mm/s (as in Fig. 3); black: v_r = v_s/√2 ≈ 11.8 mm/s.
analysis: linear
plot: families
systems: [alpha, beta]
fixed:
  ki: 0.0
# the plane of every panel; any other axis (e.g. one added by override) is a family
plane: [kp, kd]
axes:
  vr: {points: [0.002, 0.005, 0.008, 0.010, "${div:${params.vs},${sqrt:2}}", 0.015, 0.020, 0.030]}
  kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 161}
  kd: {scale: log, start: 1.0, stop: 1.0e4, num: 161}
panels:
  main:
    marks:
      black: ${div:${params.vs},${sqrt:2}}
