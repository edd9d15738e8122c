# A robust design written by `make design` (pipeline.design): System beta, objective margin,
# uncertainty set 'identified': certified worst-case margin -34.9633 1/s (nominal -40.9076 1/s),
# attained at fC=5.08533, fS=6.52247, vs=0.0156015, sigma0=2.20503e+06, sigma1=249.661, sigma2=12.9073, vr=0.0129526.
# Every other field as in the params config the design started from.
defaults:
  - params_schema
  - _self_

mt: 1.0          # kg, table mass m_t
mb: 0.5          # kg, bearing mass m_b
fS: 6.5          # N, static friction f_S
fC: 5.1          # N, Coulomb friction f_C
kfi: 40000.0     # N/m, FI stiffness k_fi
cfi: 2.0         # N·s/m, FI damping c_fi
vs: 0.0167       # m/s, Stribeck velocity v_s
sigma0: 2200000.0 # N/m, bristle stiffness σ0
sigma1: 237.0    # N·s/m, micro-damping σ1
sigma2: 14.2     # N·s/m, viscous friction σ2
ki: 1917205.5727193833 # N/(m·s), integral gain k_i; designed
kp: 54904.98930120364 # N/m, proportional gain k_p; designed
kd: 310.4146560734113 # N·s/m, derivative gain k_d; designed
vr: 0.01         # m/s, reference velocity v_r
uk: 1.0          # 1, FI stiffness scaling υ_k
uc: 1.0          # 1, FI damping scaling υ_c
ut: 1.0          # 1, table mass scaling υ_t
ub: 1.0          # 1, bearing mass scaling υ_b
