name: generation
variants: [lsp_det, lsp]  # Table III rows besides the Incremental Algorithm and the human descriptions
train_overrides: []       # extra overrides for variants trained on demand
