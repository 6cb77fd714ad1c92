# @package _global_
# Relation thresholds (issue 16; lsp_torch/learning/calibration.py, rule=youden): the relation labels
# (experiment=relation_labels) plus, after the last epoch, each relation's bias moved to the threshold that best
# tells the pairs the training explanations rely on from all pairs of the training scenes (Youden's J), so "in
# front of" holds of the pairs in front and not of every pair; the category biases are left where training put them.
#   python evaluate.py task=denotation data=gre3d3 experiment=relation_thresholds 'task.variants=[lsp_det]' run_dir=R
#   python evaluate.py task=generation data=gre3d3 experiment=relation_thresholds 'task.variants=[lsp_det]' run_dir=R
# Chosen for GRE3D3's Table III on the full inner cross-validation of its training folds (dev_folds=4
# dev_splits=4, seeds 0-2; session 30), never on the test folds: unique 0.820 against relation_labels' 0.779
# (0.887 / 0.837 / 0.737 against 0.825 / 0.775 / 0.737), all objects 0.939 against 0.936, Table I 0.953 against
# 0.950. Two rounds, as calibration's other uses; not tuned.
defaults:
  - relation_labels

trainer:
  calibration:
    rounds: 2
    categories: false
    rule: youden
