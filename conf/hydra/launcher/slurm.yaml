# A Slurm cluster through submitit: python train.py -m hydra/launcher=slurm model=lsp,lsp_det seed=0,1,2
# (needs the cluster extra: pip install -e '.[cluster]')
defaults:
  - submitit_slurm

timeout_min: 60
cpus_per_task: 2
mem_gb: 8
nodes: 1
