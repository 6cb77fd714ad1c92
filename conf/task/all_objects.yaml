# The all-objects evaluation alone (also part of task=denotation): every annotated object of every held-out
# scene, described by a template that is unique by the annotation, grounded by the fold model that held it out.
name: all_objects
variants: [lsp_det, lsp_det_relational, lsp_det_soft, lsp]
tables: false
probe_model: lsp_det
# All-objects templates use only the values and relations the corpus's people name at least this often
# (0: every one gold_lexicon.json lists, as before session 21; GRE3D3 never names "behind" or "below")
min_uses: 1
train_overrides: []  # extra overrides for variants trained on demand
