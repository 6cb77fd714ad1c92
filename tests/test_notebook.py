"""The walkthrough notebook runs top to bottom (a small configuration: one fold, one epoch)."""

from __future__ import annotations

import os

import nbformat
import pytest
from nbclient import NotebookClient

from lsp_torch.config import PROJECT_ROOT


@pytest.mark.slow
def test_walkthrough_notebook_runs(shared, tmp_path) -> None:  # type: ignore[no-untyped-def]
    nb = nbformat.read(PROJECT_ROOT / "notebooks" / "walkthrough.ipynb", as_version=4)
    os.environ["LSP_SHARED"] = str(shared)
    NotebookClient(nb, timeout=900, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "held-out accuracy after one epoch" in text and "λx." in text and "referent:" in text
    assert any("image/png" in o.get("data", {}) for o in outputs)
