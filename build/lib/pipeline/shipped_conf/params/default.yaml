# Table 1 (stage and friction parameters, measured) and Eq. 17 (default gains).
defaults:
  - params_schema
  - _self_

mt: 1.0          # kg, table mass
mb: 0.5          # kg, bearing mass
fS: 6.5          # N, static friction
fC: 5.1          # N, Coulomb friction
kfi: 4.0e4       # N/m, friction-isolator stiffness
cfi: 2.0         # N·s/m, friction-isolator damping
vs: 0.0167       # m/s, Stribeck velocity
sigma0: 2.2e6    # N/m, bristle stiffness
sigma1: 237.0    # N·s/m, micro-damping
sigma2: 14.2     # N·s/m, viscous friction
ki: 1.0e6        # N/(m·s), integral gain (0 = PD)
kp: 2.0e4        # N/m, proportional gain
kd: 2.0e2        # N·s/m, derivative gain
vr: 0.010        # m/s, reference velocity
uk: 1.0          # υk, scales kfi
uc: 1.0          # υc, scales cfi
ut: 1.0          # υt, scales mt
ub: 1.0          # υb, scales mb
