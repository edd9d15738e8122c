# The identified friction with its intervals (Figs. 18–19), over the reference velocities
# 2–50 mm/s. Written by `python -m pipeline.uncertainty` from the fits of:
#   data/measurements/steady_state_friction.csv: fC, fS, vs, sigma2 (95 % intervals, loss=soft_l1)
#   data/measurements/frf.csv: sigma0, sigma1 (95 % intervals, loss=soft_l1)
defaults:
  - uncertainty_schema
  - _self_

name: identified
description: identified friction (95 % intervals of Figs. 18–19), vr 2–50 mm/s
ranges:
  fC: [5.085328188347698, 5.189669372951431]   # N, Coulomb friction f_C
  fS: [6.494312080412575, 6.5224681803625035]   # N, static friction f_S
  vs: [0.015601532103473849, 0.01672558553209747]   # m/s, Stribeck velocity v_s
  sigma2: [12.907258078838252, 14.55566940054012]   # N·s/m, viscous friction σ2
  sigma0: [2183888.924066409, 2205031.5227052043]   # N/m, bristle stiffness σ0
  sigma1: [231.06149728975282, 249.66129445506488]   # N·s/m, micro-damping σ1
  vr: [0.002, 0.05]   # m/s, reference velocity range
