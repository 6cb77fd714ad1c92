# python evaluate.py task=perception|oracle|denotation|all_objects|generation [data=synthetic|gre3d3|stars2] report_path=F
defaults:
  - _self_
  - paths: default
  - data: synthetic
  - segmentation: auto
  - features: default
  - parser: default
  - model: lsp_det
  - solver: lp
  - trainer: default
  - logger: tensorboard
  - generation: default
  - task: perception
  - experiment: null

seed: 0
seeds: null        # e.g. [0,1,2]: the task once per seed on <run_dir>/seed<S>, with mean and sd of every figure
report_path: null  # JSON report; relative paths are taken from where the command was started
split: scene       # task=denotation: held-out scene groups, or participant
folds: 5
dev_folds: 0       # as in train.yaml: k >= 2 evaluates on development folds inside the training folds
dev_splits: 1      # as in train.yaml: how many of the k inner splits are held out in turn
n_jobs: 2
torch_threads: 1   # intra-op threads a process (as in train.yaml)
run_dir: null      # task=denotation|generation: trained runs, one folder per model variant (trained first when missing)

hydra:
  run:
    dir: ${paths.output_dir}/evaluate/${task.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
