# A Ray cluster: python train.py -m hydra/launcher=ray_cluster ...   (needs the cluster extra)
defaults:
  - ray

ray:
  init:
    address: auto
  remote:
    num_cpus: 2
