# Fig. 5: PID stability classes in the kp–ki plane (kd at its default) and the
# kd–ki plane (kp at its default): stable at vr = 10 mm/s and in the isolated
# limit (yellow); unstable at 10 mm/s but stable isolated (orange); unstable in
# both (blue). The isolated limit is the exact ρf → 0 limit (Eq. 36).
defaults:
  - figure_schema
  - _self_

name: fig05
title: PID stability classes, coupled against isolated friction dynamics
caption: >-
  Stability region of System α and β under PID control: yellow, stable at
  v_r = 10 mm/s and with the friction dynamics isolated (|v_r| ≫ v_s); orange,
  unstable at 10 mm/s but stable isolated; blue, unstable in both.
analysis: linear
plot: classes
isolated: true
systems: [alpha, beta]
axes:
  ki: {scale: log, start: 1.0e3, stop: 1.0e9, num: 161}
panels:
  kp_ki:
    plane: [kp, ki]
    title: $k_p$–$k_i$ plane
    axes:
      kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 161}
  kd_ki:
    plane: [kd, ki]
    title: $k_d$–$k_i$ plane
    axes:
      kd: {scale: log, start: 1.0, stop: 1.0e4, num: 161}
