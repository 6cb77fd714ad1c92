# LSP+det, soft reading: uniqueness as a penalised slack.
defaults:
  - lsp_det
  - _self_
name: lsp_det_soft
reading: soft
