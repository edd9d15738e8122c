# A SLURM cluster through dask-jobqueue (pinned in requirements.lock: make venv installs it).
#   .venv/bin/python -m pipeline.compute figure=fig12 cluster=slurm cluster.jobqueue.jobs=8
# Each job runs `processes` single-threaded workers; every key under jobqueue but kind and jobs
# is passed to dask_jobqueue.SLURMCluster (queue, account, walltime, job_extra_directives, …).
defaults:
  - cluster_schema
  - _self_

address: null
progress: true
jobqueue:
  kind: slurm
  jobs: 4
  cores: 8
  processes: 8
  memory: 16GB
  walltime: "02:00:00"
  queue: null
  account: null
  python: null            # null: the interpreter running the compute stage (the venv's), by absolute path
  interface: null         # the network interface of scheduler and workers (e.g. ib0, lo); null: all of them
  local_directory: /tmp
