# Friction identification (the paper's appendix, Figs. 18–19): which measurements,
# which loss, where the identified parameter set goes. Paths are relative to the
# repository. Formats: data/measurements/README.md.
defaults:
  - identification_schema
  - _self_

steady_state_csv: data/measurements/steady_state_friction.csv
frf_csv: data/measurements/frf.csv
loss: soft_l1          # linear | soft_l1 | huber | cauchy (scipy.optimize.least_squares)
f_scale_force: 0.1     # N: residual scale of the robust loss, stage 1
f_scale_frf: 0.1       # relative: residual scale of the robust loss, stage 2
confidence: 0.95
write_params: conf/params/identified.yaml   # then any sweep can use params=identified
