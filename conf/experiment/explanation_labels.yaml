# @package _global_
# The gold explanation's instances as labels (issue 16; lsp_torch/learning/explanation_labels.py):
#   python train.py experiment=explanation_labels
# Weights chosen on data=synthetic_biased, seed 0, by all-objects and its relational rows (session 20's grid:
# relations {0.3, 1, 3} x categories {0, 0.3, 1, 3, 10} x unlabelled {0.03, 0.1, 0.3}); GRE3D3 and the default
# synthetic corpus were not looked at before the choice.
trainer:
  explanation_labels:
    relations: 3.0
    categories: 3.0
    unlabelled: 0.1
