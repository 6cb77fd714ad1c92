# LSP+det, relational reading: under an existential, each referent has exactly one landmark of the marked set.
defaults:
  - lsp_det
  - _self_
name: lsp_det_relational
reading: relational
