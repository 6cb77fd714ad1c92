# @package _global_
# Relation labels (issue 16; lsp_torch/learning/explanation_labels.py): GRE3D3's denotation setting
# (experiment=exclusive_words) plus the gold explanation's relation pairs as labels, so "on top of" is taught on
# the pair the explanation relies on (true), the pairs a "the" rules out (false) and its other pairs (weakly false):
#   python evaluate.py task=denotation data=gre3d3 experiment=relation_labels 'task.variants=[lsp_det]' run_dir=R
#   python evaluate.py task=generation data=gre3d3 experiment=relation_labels 'task.variants=[lsp_det]' run_dir=R
# Chosen for GRE3D3's Table III on the full inner cross-validation of its training folds (dev_folds=4
# dev_splits=4, seeds 0-2; session 29), never on the test folds: unique 0.779 against exclusive_words' 0.757. The
# same folds leave denotation level (all objects 0.936 against 0.937), so experiment=exclusive_words stays the
# denotation setting. Weight 1 against 3 on the one-split development folds (dev_folds=4, seeds 0-2): Table III
# 0.784 / 0.783, all objects 0.964 / 0.958, Table I 0.971 / 0.947. Categories are not labelled (session 20's
# category labels harm on GRE3D3); unlabelled 0.1 and the margin 1 are the defaults, not tuned.
defaults:
  - exclusive_words

trainer:
  explanation_labels:
    relations: 1.0
