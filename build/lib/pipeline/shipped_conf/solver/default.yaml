# The nonlinear simulations (Section 5): RODAS4 with error control, horizon in
# non-dimensional time t_n = ω_n·t, tail metrics over the last half.
defaults:
  - solver_schema
  - _self_

method: rodas4        # or rodas5 (order 5, eight stages)
rtol: 1.0e-6
atol: 1.0e-6          # relative to each state's natural size
max_steps: 400000     # per trajectory: its own budget
divergence: 1.0e4     # |ε| > 1e4·f_f,0/k_p or |ε̇| > 1e4·v_r: diverged
h0: 1.0e-7            # s
horizon_tn: 300.0
tail: 0.5
tail_samples: 3000
samples: 3001
stick_velocity: 1.0e-4   # m/s
lyapunov_transient_tn: 200.0   # left out of the Lyapunov exponent
lyapunov_checkpoints: 20
poincare_points: 4000
