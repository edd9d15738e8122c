# Beyond the paper — Eq. 35 measured on the model: the critical kd under PD (the lower edge of the
# stable kd range at the default kp and vr) as σ0 grows, its limit σ0 → ∞ from the limit of the
# characteristic polynomial, and the worst-case vr by a bounded 1-D optimisation (Brent), for α and β.
# Eq. 35 as printed and as derived from Eq. 33–34 are drawn beside the model (α).
defaults:
  - figure_schema
  - _self_

name: fig29
title: "Eq. 35 measured — the critical $k_d$ as σ0 grows, and the worst-case $v_r$"
caption: >-
  PD control at k_p = 2e4 N/m. Top: the critical k_d (lower edge of the stable k_d range) at
  v_r = 10 mm/s against σ0, by bisection on the eigenvalue margin (dots) and on Routh–Hurwitz
  (crosses); solid: the σ0 → ∞ limit of the characteristic polynomial; for α also Eq. 35 as printed
  (dotted) and as derived with ρ_f's factor 2 (dashed). Bottom: the critical k_d against v_r at the
  default σ0 and in the limit, with the worst-case v_r from the optimisation (circles); grey: v_s/√2.
analysis: eq35
plot: eq35
systems: [alpha, beta]
options:
  eq35:
    sigma0_factors: [1.0, 10.0, 100.0, 1000.0, 10000.0]
    sigma1_factors: [0.0, 1.0, 2.0]
    vr_range: [0.005, 0.025]
    seeds: 41
