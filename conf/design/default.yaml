# make design: choose gains (and optionally the FI scalings υk, υc) within bounds, robustly over the
# uncertainty set (uncertainty=identified|payload|…). Read by pipeline.design only.
system: beta               # alpha or beta
objective: margin          # margin: minimise the worst-case margin; bandwidth: maximise kp/mα subject to
                           #   worst-case margin ≤ −required_margin
required_margin: 2.0       # 1/s, for objective=bandwidth
bounds:                    # log-uniform search boxes; a variable absent here stays at its params value
  kp: [3.0e3, 3.0e5]
  kd: [10.0, 3.0e3]
  ki: [1.0e4, 1.0e7]
# uk: [0.25, 4.0]          # add to design the FI stiffness / damping scalings (System β)
# uc: [0.25, 100.0]
seed: 1
maxiter: 25                # differential-evolution generations
popsize: 10                # per variable
write_params: conf/params/designed.yaml
