"""lsp_torch."""
