# Fig. 19 (appendix): FRF magnitude from servo force to table displacement,
# measured and identified (σ0, σ1 of Eq. 40, with m_α known and σ2 from Fig. 18).
defaults:
  - figure_schema
  - _self_

name: fig19
title: FRF magnitude, measured and identified (Eq. 40)
caption: >-
  Measured and identified magnitude of the FRF from servo force to table
  displacement, G(s) = 1/(m_α s² + (σ1 + σ2) s + σ0); σ0, σ1 fitted with
  m_α = 1.5 kg and σ2 from the steady-state fit. Synthetic measurements.
analysis: identification
plot: frf
systems: [alpha]
