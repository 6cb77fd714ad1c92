# One quick epoch, for tests and smoke runs.
defaults:
  - default
  - _self_
epochs: 1
eval_every: 0
progress: false
