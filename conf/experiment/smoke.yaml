# @package _global_
# One fold, one epoch, no images: a run that finishes in about a minute
defaults:
  - override /trainer: fast
fold_subset: [0]
logger:
  images: 0
