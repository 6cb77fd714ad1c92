# python train.py [model=lsp|lsp_det|lsp_det_relational|lsp_det_soft] [split=scene|participant] [seed=N]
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
  - experiment: null
  - hparams_search: null
  - override hydra/launcher: local   # conf/hydra/launcher: local (joblib), ray_local, ray_cluster, slurm

seed: 0
split: scene      # scene: held-out scene groups (honest on GRE3D3); participant: held-out people, as the paper
folds: 5
dev_folds: 0      # k >= 2: train and report on development folds inside each fold's training part (its units split
                  # k ways, the first held out), never on its test part: what a setting is chosen on (sweeps do)
dev_splits: 1     # with dev_folds=k: the first 1..k inner splits each held out in turn (k: a full inner
                  # cross-validation, k times the development examples; fold j*folds+f holds out split j of fold f)
fold_subset: null # e.g. [0] to train one fold
n_jobs: 2         # folds trained in parallel processes (set 1 inside sweeps that already run jobs in parallel)
torch_threads: 1  # intra-op threads a process: a scene's tensors are small (1 thread: 3x faster classifier scores than 2 on this machine)
run_dir: null     # where checkpoints, TensorBoard logs and metrics go; default: Hydra's run folder

hydra:
  run:
    dir: ${paths.output_dir}/train/${model.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${paths.output_dir}/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.override_dirname}
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [data.root, paths.cache_dir, paths.output_dir, run_dir, n_jobs, trainer.progress]
