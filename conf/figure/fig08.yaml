# Fig. 8: non-dimensional root loci (Eq. 30–32) of α and β along kp and along
# kd, the other gains at their defaults (ki = 1e6); λz (the mode living in z, by
# its participation factor) left out and its range printed. Each eigenvalue is
# followed continuously (eigenvalue distance and eigenvector continuity) and
# keeps its colour; dashed where that branch has Re λ > 0; "x" at the start,
# "+" at the end.
defaults:
  - figure_schema
  - _self_

name: fig08
title: Non-dimensional root loci along $k_p$ and $k_d$
caption: >-
  Non-dimensional root locus of System α and β with respect to kp and kd
  (v_r = 10 mm/s, k_i = 1e6 N/(m·s)); colours distinguish eigenvalues; dashed:
  the branch has Re λ > 0, solid: Re λ < 0; x: start, +: end of the locus; the
  bristle eigenvalue λz is left out.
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
