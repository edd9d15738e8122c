# Beyond the paper — Hopf curves of the slipping equilibrium by continuation, coloured by the sign of
# their first Lyapunov coefficient l1 (supercritical / subcritical), with the special points
# (double Hopf, generalized Hopf, zero–Hopf, Bogdanov–Takens) marked, over the linear stable region:
# Fig. 3's kp–kd plane (PD, ki = 0) and Fig. 5's kp–ki plane (PID, kd default), α and β; and, bottom row,
# β under PD in Fig. 4's kp–kd plane at v_r = 5 and 20 mm/s, where the boundary has subcritical stretches
# bounded by generalized Hopf points (the linear map is optimistic there).
# The grid only seeds the curves (its refined boundary vertices): the curves themselves come from
# pseudo-arclength continuation to a corrector tolerance of 1e-12, so a coarse 61 × 61 grid suffices.
defaults:
  - figure_schema
  - _self_

name: fig22
title: Hopf curves and their criticality
caption: >-
  Hopf curves of the slipping equilibrium traced by pseudo-arclength continuation, blue
  where the first Lyapunov coefficient l1 < 0 (supercritical: a small stable limit cycle grows as √μ past
  the boundary), red where l1 > 0 (subcritical: an unstable cycle surrounds the stable equilibrium, which
  coexists with a large oscillation); solid where the curve bounds the stable region (shaded), thin dashed
  where it runs inside the unstable region; special points marked. Top two rows at v_r = 10 mm/s, System α
  left and β right: PD (k_i = 0) in the k_p–k_d plane (Fig. 3), and PID in the k_p–k_i plane (Fig. 5); every
  stretch of the stability boundary there is supercritical. Bottom row: System β under PD at v_r = 5 and
  20 mm/s (Fig. 4's plane): part of the boundary's lower branch is subcritical (red), bounded by generalized
  Hopf points (l1 = 0); crossing it, the equilibrium loses stability with a jump to a large oscillation, and
  just inside the shaded region a stable equilibrium coexists with it.
analysis: hopf
plot: hopf
systems: [alpha, beta]
panels:
  kp_kd:
    plane: [kp, kd]
    title: PD, $k_p$–$k_d$, $v_r$ = 10 mm/s (Fig. 3)
    fixed:
      ki: 0.0
    axes:
      kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 61}
      kd: {scale: log, start: 1.0, stop: 1.0e4, num: 61}
  kp_ki:
    plane: [kp, ki]
    title: PID, $k_p$–$k_i$, $v_r$ = 10 mm/s (Fig. 5)
    axes:
      kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 61}
      ki: {scale: log, start: 1.0e3, stop: 1.0e9, num: 61}
  vr5:
    plane: [kp, kd]
    systems: [beta]
    title: PD, $v_r$ = 5 mm/s (Fig. 4's plane, zoomed)
    fixed:
      ki: 0.0
      vr: 0.005
    axes:
      kp: {scale: log, start: 1.0e4, stop: 2.0e5, num: 61}
      kd: {scale: log, start: 20.0, stop: 2.0e3, num: 61}
  vr20:
    plane: [kp, kd]
    systems: [beta]
    title: PD, $v_r$ = 20 mm/s (Fig. 4's plane, zoomed)
    fixed:
      ki: 0.0
      vr: 0.02
    axes:
      kp: {scale: log, start: 1.0e4, stop: 2.0e5, num: 61}
      kd: {scale: log, start: 20.0, stop: 2.0e3, num: 61}
