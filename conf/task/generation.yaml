name: generation
variants: [lsp_det, lsp]  # Table III rows besides the Incremental Algorithm and the human descriptions
objects: targets          # targets: each held-out scene's target, weighted by its descriptions (Table III) | all: every annotated object once
train_overrides: []       # extra overrides for variants trained on demand
