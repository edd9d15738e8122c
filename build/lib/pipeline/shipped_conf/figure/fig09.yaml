# Fig. 9: System β; the kp–kd boundary at the default ki for families of the
# FI scalings υk (stiffness) and υc (damping). Red: the default (υ = 1).
defaults:
  - figure_schema
  - _self_

name: fig09
title: System β boundary against the friction-isolator design
caption: >-
  Boundary of the stable kp–kd region of System β for families of υk and υc
  (v_r = 10 mm/s, k_i = 1e6 N/(m·s)); red: the default design.
analysis: linear
plot: families
systems: [beta]
# the plane of every panel; any other axis (e.g. one added by override) is a family
plane: [kp, kd]
axes:
  kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 161}
  kd: {scale: log, start: 1.0, stop: 1.0e4, num: 161}
panels:
  uk:
    title: FI stiffness $\upsilon_k$
    axes:
      uk: {points: [0.3, 1.0, 3.0, 10.0, 30.0]}
  uc:
    title: FI damping $\upsilon_c$
    axes:
      uc: {points: [0.3, 1.0, 3.0, 10.0, 30.0, 100.0]}
