# @package _global_
# Relation words that never describe one pair compete (issue 16; lsp_torch/learning/exclusivity.py): the object
# nouns' settings plus trainer.exclusivity.relations, so "on top of" learns to be false of a ball in front of a cube:
#   python train.py experiment=relation_words
#   python evaluate.py task=generation data=gre3d3 experiment=relation_words run_dir=R
# Chosen for generation (Table III) on GRE3D3's development folds inside the training folds (dev_folds=4, seeds
# 0-2; session 23), never on the test folds: unique 0.702 object nouns, 0.849 with relations 0.3, 0.533 with 1.0.
# The same development folds do not choose it for finding objects (all objects 0.958 object nouns, 0.916 with
# 0.3, 0.868 with 1.0), so experiment=object_nouns stays the denotation setting. The margin is the exclusivity
# prior's 1, not tuned. The full inner cross-validation (dev_folds=4 dev_splits=4, seeds 0-2; session 28) does not
# choose it: unique 0.700 against the object nouns' 0.692 and experiment=exclusive_words' 0.757 (the choice).
defaults:
  - object_nouns

trainer:
  exclusivity:
    relations: 0.3
