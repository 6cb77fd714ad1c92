# @package _global_
# Annotated boxes instead of segmentation: python train.py experiment=oracle_boxes
defaults:
  - override /segmentation: oracle
