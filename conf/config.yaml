# Top-level config: one group per axis of choice. Override anything on the
# command line, e.g.  python -m pipeline.compute figure=fig03 params.sigma0=1e7
defaults:
  - config_schema
  - params: default
  - figure: fig03
  - cluster: local
  - solver: default
  - identification: default
  - uncertainty: identified
  - design: default
  - _self_

paths:
  outputs: outputs

hydra:
  job:
    chdir: false
  job_logging:
    root:
      level: WARNING
    loggers:
      distributed:
        level: WARNING
  run:
    dir: ${paths.outputs}/hydra/${figure.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${paths.outputs}/hydra/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
