# Fig. 10: System β at the default gains and vr: stability over the design
# planes υk–υc and υt–υb, the boundary in red.
defaults:
  - figure_schema
  - _self_

name: fig10
title: System β stability over the design parameters at the default gains
caption: >-
  Stability of System β over the design parameters with the default PID gains
  and v_r (Eq. 17); red: the boundary of the stable domain.
analysis: linear
plot: region
systems: [beta]
panels:
  uk_uc:
    plane: [uk, uc]
    title: FI stiffness and damping
    axes:
      uk: {scale: log, start: 1.0e-2, stop: 1.0e2, num: 201}
      uc: {scale: log, start: 1.0e-2, stop: 1.0e3, num: 201}
  ut_ub:
    plane: [ut, ub]
    title: table and bearing masses
    axes:
      ut: {scale: log, start: 0.1, stop: 10.0, num: 201}
      ub: {scale: log, start: 0.1, stop: 10.0, num: 201}
