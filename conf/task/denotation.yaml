name: denotation
variants: [lsp_det, lsp_det_relational, lsp_det_soft, lsp]  # Table I/II rows; lsp_det is the literal reading
probe_model: lsp_det
train_overrides: []  # extra overrides for variants trained on demand, e.g. ["trainer.epochs=2"]
