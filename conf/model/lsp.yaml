# LSP: determiners mean nothing (λf.f); everything else as LSP+det.
defaults:
  - lsp_det
  - _self_
name: lsp
determiners: lsp
