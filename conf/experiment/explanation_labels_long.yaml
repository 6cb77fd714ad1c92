# @package _global_
# The explanation labels trained longer (issue 16): synthetic_biased's setting in session 31 (session 32 adds the
# exclusivity prior after a warm-up: experiment=exclusive_labels_long). Its landmarks are named in a fifth
# of 600 descriptions and every target is a mug, so which object "the box" picks is latent and settles over many
# passes; four epochs (the default, set on GRE3D3 in session 2) stop it half way.
#   python evaluate.py task=denotation data=synthetic_biased experiment=explanation_labels_long 'task.variants=[lsp_det]'
# Chosen on data=synthetic_biased, seed 0 (session 31; tuning is allowed on the synthetic corpus): all objects
# 0.750 at 4 epochs, 0.807 at 8, 0.820 at 12, 0.822 at 16, 0.845 at 24, 0.855 at 48. Not measured on the human
# corpora (their settings are chosen on their own development folds).
defaults:
  - explanation_labels

trainer:
  epochs: 48
