# A dask LocalCluster on this machine (2 worker processes, one thread each).
# Join a running scheduler instead with  cluster.address=tcp://HOST:PORT
defaults:
  - cluster_schema
  - _self_

address: null
n_workers: 2
threads_per_worker: 1
processes: true
progress: true
