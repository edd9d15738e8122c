# Fig. 18 (appendix): steady-state friction against velocity (Eq. 37), measured
# and identified (fC, fS, vs, σ2 by nonlinear least squares).
defaults:
  - figure_schema
  - _self_

name: fig18
title: Steady-state friction against velocity, measured and identified (Eq. 37)
caption: >-
  Measured and identified steady-state friction f_ss against velocity; f_C,
  f_S, v_s and σ2 fitted by nonlinear least squares (intervals from the
  Jacobian). The shipped measurements are synthetic: Table 1 with seeded noise.
analysis: identification
plot: stribeck
systems: [alpha]
