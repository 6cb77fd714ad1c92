"""Shared fixtures: the GRE3D3 corpus beside the project (``../shared``, or ``LSP_SHARED``)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from lsp_torch.config import PROJECT_ROOT

SHARED = Path(os.environ.get("LSP_SHARED", PROJECT_ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def shared() -> Path:
    if not (SHARED / "data" / "gre3d3" / "scenes.json").is_file():
        pytest.fail(f"the shared corpus is not at {SHARED} (set LSP_SHARED)")
    return SHARED


@pytest.fixture(scope="session")
def gre3d3_root(shared: Path) -> Path:
    return shared / "data" / "gre3d3"


@pytest.fixture(scope="session")
def gold_lexicon_path(shared: Path) -> Path:
    return shared / "data" / "gold_lexicon.json"


@pytest.fixture(scope="session")
def gre3d3(gre3d3_root: Path):  # type: ignore[no-untyped-def]
    from lsp_torch.data import load_corpus

    return load_corpus(gre3d3_root)
