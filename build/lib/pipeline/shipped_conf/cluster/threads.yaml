# In-process dask cluster (threads): no worker start-up cost. For small sweeps and tests.
defaults:
  - cluster_schema
  - _self_

address: null
n_workers: 1
threads_per_worker: 2
processes: false
progress: false
