name: generation
variants: [lsp_det, lsp]  # Table III rows besides the Incremental Algorithm and the human descriptions
objects: targets          # targets: each held-out scene's target, weighted by its descriptions (Table III) | all: every annotated object once
train_overrides: []       # extra overrides for variants trained on demand
# The ranking weights (generation.lsp_weight, generation.relation_weight) were first set by looking at GRE3D3's
# reported folds (seed 0). With tune, each fold chooses them from this grid by Table III unique (then relations)
# on the targets of its own training scenes, with its own model, and never sees the scenes it is scored on;
# tune: null uses conf/generation as it is (then GRE3D3's Table III is a training figure).
tune:
  lsp_weight: [10.0, 30.0, 100.0]
  relation_weight: [1.0, 3.0]
  max_targets: 40         # the most described training targets, to bound the cost on corpora with many
