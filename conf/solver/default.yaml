# The nonlinear simulations (Section 5): RODAS4 with error control, horizon in
# non-dimensional time t_n = ω_n·t, tail metrics over the last half. Every
# setting and its default is declared once, in fistage.simulation.SolverOptions
# (method, rtol, atol, max_steps, divergence, h0, horizon_tn, tail, tail_samples,
# samples, stick_velocity, lyapunov_transient_tn, lyapunov_checkpoints,
# poincare_points); override any of them here, per figure (figure.solver), or on
# the command line (solver.rtol=1e-8).
defaults:
  - solver_schema
  - _self_
