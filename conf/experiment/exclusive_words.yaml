# @package _global_
# Exclusive words (issue 16; lsp_torch/learning/exclusivity.py): the object nouns' settings plus the
# mutual-exclusivity prior, so words never said of one object (the colours, "ball"/"cube") push the weaker of two
# down on every training segment and a colour word learns its colour rather than the targets' size and shape:
#   python evaluate.py task=denotation data=gre3d3 experiment=exclusive_words 'task.variants=[lsp_det]'
# Chosen for GRE3D3's denotation on the full inner cross-validation of its training folds (dev_folds=4
# dev_splits=4, seeds 0-2, 224 all-objects rows a seed; session 28), never on the test folds: all objects 0.923
# object nouns, 0.938 with the prior (Table I 0.936 -> 0.947; colour probe accuracy 0.62-0.76 -> 0.85-0.97). The
# one-split development folds had it level (all objects 0.958 both). Chosen for GRE3D3's Table III there too
# (unique 0.757 against 0.745 adjectives without HOG, 0.700 relation_words, 0.692 object nouns) until session 29's
# experiment=relation_labels (0.779 on the same protocol) took Table III. Weight 0.3 is session 10's choice on
# synthetic_biased; the margin is the prior's default 1. Stars2's development fold 0 loses with it (0.748 -> 0.542),
# so experiment=proximity stays Stars2's setting.
defaults:
  - object_nouns

trainer:
  exclusivity:
    weight: 0.3
