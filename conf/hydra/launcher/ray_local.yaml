# A Ray cluster started on this machine for the sweep: python train.py -m hydra/launcher=ray_local ...
# (needs the cluster extra; `make test` installs it). Each job gets one CPU; set n_jobs=1 so a job does not
# start its own fold processes beside Ray's.
defaults:
  - ray

ray:
  init:
    address: null          # start a local cluster (ray_cluster.yaml joins a running one)
    num_cpus: 2
    include_dashboard: false
  remote:
    num_cpus: 1
