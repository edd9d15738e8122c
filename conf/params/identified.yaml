# Identified LuGre parameters (Appendix: Eq. 37 and Eq. 40); the other fields as in the base set
# (Table 1 / Eq. 17 unless overridden). Written by fistage.identification.write_params_yaml from:
#   data/measurements/steady_state_friction.csv: fC, fS, vs, sigma2, fit of the steady-state friction f_ss(v) (Eq. 37),
#     40 points, loss=soft_l1 (f_scale=0.1), residual rms 0.0262
#   data/measurements/frf.csv: sigma0, sigma1, fit of the FRF magnitude |G(j2πf)| (Eq. 40),
#     40 points, loss=soft_l1 (f_scale=0.1), residual rms 0.0174, fixed m_alpha = 1.5, sigma2 = 13.7315
defaults:
  - params_schema
  - _self_

mt: 1.0          # kg, table mass m_t
mb: 0.5          # kg, bearing mass m_b
fS: 6.508390130387539 # N, static friction f_S; identified ± 0.00694 (95 % interval 6.49431 … 6.52247)
fC: 5.1374987806495644 # N, Coulomb friction f_C; identified ± 0.0257 (95 % interval 5.08533 … 5.18967)
kfi: 40000.0     # N/m, FI stiffness k_fi
cfi: 2.0         # N·s/m, FI damping c_fi
vs: 0.01616355881778566 # m/s, Stribeck velocity v_s; identified ± 0.000277 (95 % interval 0.0156015 … 0.0167256)
sigma0: 2194460.2233858067 # N/m, bristle stiffness σ0; identified ± 5.22e+03 (95 % interval 2.18389e+06 … 2.20503e+06)
sigma1: 240.36139587240885 # N·s/m, micro-damping σ1; identified ± 4.59 (95 % interval 231.061 … 249.661)
sigma2: 13.731463739689186 # N·s/m, viscous friction σ2; identified ± 0.406 (95 % interval 12.9073 … 14.5557)
ki: 1000000.0    # N/(m·s), integral gain k_i
kp: 20000.0      # N/m, proportional gain k_p
kd: 200.0        # N·s/m, derivative gain k_d
vr: 0.01         # m/s, reference velocity v_r
uk: 1.0          # 1, FI stiffness scaling υ_k
uc: 1.0          # 1, FI damping scaling υ_c
ut: 1.0          # 1, table mass scaling υ_t
ub: 1.0          # 1, bearing mass scaling υ_b
