# @package _global_
# The gold explanation's instances as labels (issue 16; lsp_torch/learning/explanation_labels.py):
#   python train.py experiment=explanation_labels
# Chosen on data=synthetic_biased, seed 0, by all-objects and its relational rows (session 20: relations
# {0, 0.3, 1, 3} x categories {0, 0.3, 1, 3, 10} x unlabelled {0.03, 0.1, 0.3}, then a landmark's words only
# against the referent's too: 0.794 against 0.744). GRE3D3 and the default synthetic corpus were measured after the
# choice; on GRE3D3 it does harm (README, "Word meanings from target-biased data").
trainer:
  explanation_labels:
    relations: 3.0
    categories: 3.0
    unlabelled: 0.1
    referent_words: false
