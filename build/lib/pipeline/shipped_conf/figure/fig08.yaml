# Fig. 8: non-dimensional root loci (Eq. 30–32) of α and β along kp and along
# kd, the other gains at their defaults (ki = 1e6); λz left out. Each
# eigenvalue is followed continuously and keeps its colour; dashed where the
# system is unstable; "x" at the start, "+" at the end.
defaults:
  - figure_schema
  - _self_

name: fig08
title: Non-dimensional root loci along $k_p$ and $k_d$
caption: >-
  Non-dimensional root locus of System α and β with respect to kp and kd
  (v_r = 10 mm/s, k_i = 1e6 N/(m·s)); colours distinguish eigenvalues; dashed:
  unstable, solid: stable; x: start, +: end of the locus.
analysis: locus
plot: locus
systems: [alpha, beta]
panels:
  kp:
    title: along $k_p$
    axes:
      kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 801}
  kd:
    title: along $k_d$
    axes:
      kd: {scale: log, start: 1.0, stop: 1.0e4, num: 801}
