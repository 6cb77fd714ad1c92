name: denotation
variants: [lsp_det, lsp_det_relational, lsp_det_soft, lsp]  # Table I/II rows; lsp_det is the literal reading
probe_model: lsp_det
# All-objects templates use only the values and relations the corpus's people name at least this often
# (0: every one gold_lexicon.json lists, as before session 21; GRE3D3 never names "behind" or "below")
min_uses: 1
train_overrides: []  # extra overrides for variants trained on demand, e.g. ["trainer.epochs=2"]
