# @package _global_
# python train.py -m hparams_search=optuna   (maximises accuracy on development folds inside the training folds:
# the folds a result is reported on are never looked at; evaluate the chosen setting with dev_folds=0 after)
defaults:
  - override /hydra/sweeper: optuna
  - override /hydra/sweeper/sampler: tpe

dev_folds: 4

hydra:
  sweeper:
    direction: maximize
    study_name: lsp_torch
    n_trials: 20
    n_jobs: 1
    sampler:
      seed: ${seed}
    params:
      trainer.lr: tag(log, interval(0.03, 1.0))
      trainer.l2: tag(log, interval(0.01, 3.0))
      parser.beam: choice(8, 12, 16)
      trainer.epochs: range(2, 8)
