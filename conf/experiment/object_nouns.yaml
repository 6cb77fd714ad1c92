# @package _global_
# Object nouns (issue 16): named by shape, not by size or place (lsp_torch/learning/shape_bias.py), and some
# object noun is true of every segment of a training scene (lsp_torch/learning/object_kind.py):
#   python train.py experiment=object_nouns
# Chosen on GRE3D3's development folds inside the training folds (dev_folds=4, seeds 0-2; session 22), never on
# the test folds: all objects (mean of the seeds) 0.771 paper's learner, 0.910 shape bias alone, 0.829 object kind
# alone (weight 1); with both, object kind weight 0.3 / 1 / 3: 0.952 / 0.958 / 0.899 (Table I 0.931 / 0.932 /
# 0.881). The margin stays the exclusivity prior's 1, not tuned.
defaults:
  - shape_bias

trainer:
  object_kind:
    weight: 1.0
    margin: 1.0
