# @package _global_
# Proximity relations (issue 16; lsp_torch/perception/features.py): the object nouns' settings plus sparse relation
# features, the gap between two boxes in their sizes and whether each is the other's nearest segment, so "beside"
# and "near" are learnable on pictures of ~15 objects in rows:
#   python evaluate.py task=denotation data=stars2 experiment=proximity 'task.variants=[lsp_det]'
# Chosen for Stars2 on its development folds inside the training folds (dev_folds=4, seed 0; session 26), never on
# the test folds: all objects 0.701 object nouns (session 23), 0.646 with the mask contact terms, 0.854 with these
# (relational rows 0.426 -> 0.721, Table I 0.488 -> 0.630; "beside" probe accuracy 0.98, AUC 0.98). GRE3D3's
# development folds (seeds 0-2) do not choose it (all objects 0.941 against 0.958, one row behind on two seeds;
# Table I 0.933 against 0.932), so experiment=object_nouns stays GRE3D3's setting.
defaults:
  - object_nouns

features:
  proximity_relations: true
