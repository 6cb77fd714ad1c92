"""Shared fixtures: the GRE3D3 corpus beside the project (``../shared``, or ``LSP_SHARED``)."""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

import pytest

from lsp_torch.config import PROJECT_ROOT

SHARED = Path(os.environ.get("LSP_SHARED", PROJECT_ROOT.parent / "shared"))


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Files holding slow end-to-end runs first: with several workers (``make test``) the longest start at once
    and the quick files fill in around them, instead of one long run starting last."""
    slow_files = {item.path for item in items if item.get_closest_marker("slow") is not None}
    items.sort(key=lambda item: item.path not in slow_files)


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


@pytest.fixture(scope="session")
def small_corpus(tmp_path_factory, gre3d3_root) -> Path:
    """Four scene groups of GRE3D3 with twelve descriptions each."""
    root = tmp_path_factory.mktemp("small")
    scenes = json.loads((gre3d3_root / "scenes.json").read_text())
    keep = {"1", "11", "2", "12", "3", "13", "4", "14"}
    scenes["scenes"] = {k: v for k, v in scenes["scenes"].items() if k in keep}
    (root / "scenes.json").write_text(json.dumps(scenes))
    os.symlink(gre3d3_root / "stimuli_clean", root / "stimuli_clean")
    os.symlink(gre3d3_root / "stimuli", root / "stimuli")
    text = (gre3d3_root / "descriptions.csv").read_bytes().decode("latin-1").replace("\r", "\n")
    rows = list(csv.reader(io.StringIO(text)))
    per_scene: dict[str, int] = {}
    out = [rows[0]]
    for r in rows[1:]:
        if r and r[1] in keep and per_scene.get(r[1], 0) < 6:
            per_scene[r[1]] = per_scene.get(r[1], 0) + 1
            out.append(r)
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\r").writerows(out)
    (root / "descriptions.csv").write_bytes(buf.getvalue().encode("latin-1"))
    return root


def interact_cfg(tmp: Path, *extra: str):  # type: ignore[no-untyped-def]
    """The interact config on six synthetic scenes (unless ``extra`` names other data)."""
    from hydra import compose, initialize_config_dir

    data = [] if any(e.startswith("data=") for e in extra) else ["data=synthetic", "data.generator.scenes=6"]
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        return compose("interact", overrides=[*data, f"paths.cache_dir={tmp / 'cache'}", f"log_dir={tmp / 'log'}",
                                              "speak=false", *extra])  # fmt: skip


@pytest.fixture()
def client(tmp_path: Path):  # type: ignore[no-untyped-def]
    """The page's API in process (six synthetic scenes, an empty model) and the interaction behind it."""
    from fastapi.testclient import TestClient

    from lsp_torch.interactive.app import build_interaction, create_app

    interaction = build_interaction(interact_cfg(tmp_path))
    with TestClient(create_app(interaction)) as c:
        yield c, interaction
    interaction.learner.stop()
