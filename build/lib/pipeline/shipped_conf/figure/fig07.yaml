# Fig. 7: System β only; the kp–kd boundary at the default ki for families of
# the friction parameters: vs (with vr = vs), fC (with fS/fC = 6.5/5.1 kept),
# σ0, σ1, σ2. Red: the default value.
defaults:
  - figure_schema
  - _self_

name: fig07
title: System β boundary against the friction parameters
caption: >-
  Boundary of the stable kp–kd region of System β (k_i = 1e6 N/(m·s)) for
  families of friction parameters; red: the default friction parameters.
analysis: linear
plot: families
systems: [beta]
# the plane of every panel; any other axis (e.g. one added by override) is a family
plane: [kp, kd]
axes:
  kp: {scale: log, start: 1.0e3, stop: 1.0e6, num: 161}
  kd: {scale: log, start: 10.0, stop: 1.0e4, num: 161}
panels:
  vs:
    title: $v_s$ (with $v_r = v_s$)
    axes:
      vs: {points: [0.005, 0.01, 0.0167, 0.025, 0.04]}
    derived:
      vr: vs
  fC:
    title: $f_C$ (with $f_S/f_C$ = 6.5/5.1)
    axes:
      fC: {points: [2.0, 3.5, 5.1, 7.0, 10.0]}
    derived:
      fS: fC * 6.5 / 5.1
  sigma0:
    title: $\sigma_0$
    axes:
      sigma0: {points: [2.2e4, 2.2e5, 2.2e6, 2.2e7, 2.2e8]}
  sigma1:
    title: $\sigma_1$
    axes:
      sigma1: {points: [0.0, 50.0, 237.0, 500.0, 1000.0]}
  sigma2:
    title: $\sigma_2$
    axes:
      sigma2: {points: [0.0, 5.0, 14.2, 30.0, 60.0]}
