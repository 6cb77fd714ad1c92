# @package _global_
# The long explanation labels with the mutual-exclusivity priors after a warm-up (issue 16): synthetic_biased's
# setting. Trained long, the latent landmark nouns learn their objects but also the look-alikes ("box" fires on
# books, "can" on bottles); once every landmark noun has learned its own objects (24 of the 48 epochs), words never
# said of one object, and relation words never said of one pair, push the weaker of two down where both are
# positive (margin 0, session 10's setting; weight 0.3 for both, as in experiment=relation_words).
#   python evaluate.py task=denotation data=synthetic_biased experiment=exclusive_labels_long 'task.variants=[lsp_det]'
# Chosen on data=synthetic_biased, seed 0 (session 32; tuning is allowed on the synthetic corpus), all objects /
# relational rows: the long labels 0.855 / 0.795; the word prior from the first epoch 0.881 / 0.692, after 24 epochs
# 0.899 / 0.718, with the relation prior as well 0.900 / 0.795 (this); with features.proximity_relations=true
# instead 0.893 / 0.769; for comparison trainer.l2 0.03 / 0.1 / 0.6 0.679 / 0.752 / 0.776, trainer.average=true
# 0.861 (0.897 with the word prior after 24). Not measured on the human corpora (their settings are chosen on their
# own development folds).
defaults:
  - explanation_labels_long

trainer:
  exclusivity:
    weight: 0.3
    relations: 0.3
    margin: 0.0
    warmup: 24
