"""Grounding a sentence: the command, the Python API and the page's find mode give one answer; bad requests are
one-line errors; an unsure answer asks, and the person's pointing comes back as a logged training example."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient
from hydra import compose, initialize_config_dir

from lsp_torch.config import PROJECT_ROOT
from lsp_torch.data.interactions import LOG_FILE
from lsp_torch.errors import InputError
from lsp_torch.experiment import train
from lsp_torch.grounding import Grounder, GroundingError
from lsp_torch.interactive.app import build_interaction, create_app
from lsp_torch.semantics.tokens import tokenize
from tests.conftest import interact_cfg

DATA = ["data=synthetic", "data.generator.scenes=6"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):  # type: ignore[no-untyped-def]
    """LSP+det on six synthetic scenes, two folds of one fast epoch; the page's data and cache are the same."""
    tmp = tmp_path_factory.mktemp("ground")
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[*DATA, "trainer=fast", "trainer.epochs=2", "folds=2", "n_jobs=1",
                                          "logger=none", f"paths.cache_dir={tmp / 'cache'}"])  # fmt: skip
    train(cfg, tmp / "run")
    return tmp


def _texts(grounder: Grounder, scene: str) -> list[str]:
    return [e.text for e in grounder.runs.corpus.examples if e.scene_id == scene][:3]


def test_command_api_and_page_give_the_same_answer(run: Path) -> None:
    grounder = Grounder.from_run(run / "run")
    interaction = build_interaction(interact_cfg(run, f"run_dir={run / 'run'}", "fold=0"))
    try:
        with TestClient(create_app(interaction)) as client:
            index = 1
            sid = client.get(f"/api/scenes/{index}").json()["id"]
            for text in _texts(grounder, sid):
                api = grounder.ground(text, scene=sid, fold=0)
                page = client.post("/api/find", json={"scene": index, "text": text}).json()
                out = run / "g.json"
                cmd = subprocess.run([sys.executable, "ground.py", f"run_dir={run / 'run'}", f"scene={sid}", "fold=0",
                                      f"text={json.dumps(text)}", f"json={out}"], cwd=PROJECT_ROOT,
                                     capture_output=True, text=True, timeout=300)  # fmt: skip
                assert cmd.returncode == 0, cmd.stderr[-2000:]
                command = json.loads(out.read_text())
                for got in (page, command):
                    assert got["segment"] == api.segment and got["parse"] == api.parse, text
                    assert got["near"] == api.near and got["ambiguous"] == api.ambiguous, text
                    assert got["margin"] == pytest.approx(api.margin), text
                assert f"referent: segment {api.segment}" in cmd.stdout or api.segment is None
    finally:
        interaction.learner.stop()


def test_a_grounding_explains_itself(run: Path) -> None:
    grounder = Grounder.from_run(run / "run")
    sid = sorted(grounder.runs.held_out[0])[0]
    train_texts = [e.text for e in grounder.runs.corpus.examples if e.scene_id not in grounder.runs.held_out[0]]
    got = next(g for t in train_texts if (g := grounder.ground(t, scene=sid)).parse)  # words fold 0 knows
    assert got.fold == 0 and got.parse and got.phrases[0].referent
    finite = [t for t in got.totals if t is not None]
    if got.segment is not None:  # the referent is the best segment, and the margin the gap to the next
        assert got.totals[got.segment] == pytest.approx(max(finite))
        if len(finite) > 1:
            assert got.margin == pytest.approx(sorted(finite)[-1] - sorted(finite)[-2])
        assert got.box == tuple(grounder.runs.perceived[sid].segments[got.segment].box)
    assert got.near == [e for e, t in enumerate(got.totals) if t is not None and t >= max(finite) - 1.0]
    assert all(p.demand for p in got.phrases) and got.summary().startswith("text: ")
    # pruned parses change nothing that matters: the best two totals and the band below the best are exact
    model, feats = grounder.runs.model(0), grounder.runs.perceived[sid].features
    for text in train_texts[:8]:
        full, _ = model.referent_totals(tokenize(text), feats)
        pruned, _ = model.referent_totals(tokenize(text), feats, within=1.0)
        if not np.isfinite(full).any():
            continue
        top = np.sort(full[np.isfinite(full)])[::-1][:2]
        assert np.sort(pruned[np.isfinite(pruned)])[::-1][:2] == pytest.approx(top), text
        band = lambda t: [e for e in range(len(t)) if np.isfinite(t[e]) and t[e] >= np.max(t) - 1.0]  # noqa: E731
        assert band(pruned) == band(full), text


def test_bad_requests_are_one_line_errors(run: Path) -> None:
    grounder = Grounder.from_run(run / "run")
    sid = next(iter(grounder.runs.corpus.scenes))
    for text, message in (("", "empty text"), ("   ", "empty text"), ("xyzzy plugh", "no known word in 'xyzzy plugh'")):
        with pytest.raises(GroundingError, match=message):
            grounder.ground(text, scene=sid)
    with pytest.raises(InputError, match="no scene 'nope'"):
        grounder.ground("the mug", scene="nope")
    with pytest.raises(InputError, match="no such image"):
        grounder.ground("the mug", image=run / "missing.png")
    for args, message in ((["scene=nope", "text=the mug"], "no scene 'nope'"), ([f"scene={sid}", "text=qqq zzz"],
                          "no known word"), ([f"image={run / 'missing.png'}", "text=the mug"], "no such image")):
        cmd = subprocess.run([sys.executable, "ground.py", f"run_dir={run / 'run'}", *args], cwd=PROJECT_ROOT,
                             capture_output=True, text=True, timeout=300)  # fmt: skip
        lines = [x for x in cmd.stderr.splitlines() if x.strip()]
        assert cmd.returncode == 2 and len(lines) == 1 and message in lines[0], cmd.stderr


def test_find_asks_when_unsure_and_learns_the_answer(run: Path) -> None:
    interaction = build_interaction(interact_cfg(run / "page", f"run_dir={run / 'run'}", "find_margin=1000"))
    try:
        with TestClient(create_app(interaction)) as client:
            assert client.post("/api/find", json={"scene": 0, "text": "zzz qqq"}).status_code == 400
            assert "empty text" in client.post("/api/find", json={"scene": 0, "text": " "}).text
            assert client.post("/api/find", json={"scene": 99, "text": "the mug"}).status_code == 404
            runs = Grounder.from_run(run / "run").runs
            unseen = next(e.text for e in runs.corpus.examples if "bottle" in e.text)  # no word fold 0 has
            got = client.post("/api/find", json={"scene": 0, "text": unseen}).json()
            assert got["ambiguous"] and got["segment"] is None and "cannot tell" in got["reply"]
            text = next(e.text for e in runs.corpus.examples  # a description made of words fold 0 knows
                        if e.scene_id not in runs.held_out[0] and client.post("/api/find", json={
                            "scene": 0, "text": e.text}).json()["segment"] is not None)  # fmt: skip
            got = client.post("/api/find", json={"scene": 0, "text": text}).json()
            assert got["ambiguous"] and "which one" in got["reply"] and len(got["near"]) >= 2
            before = interaction.learner.version
            answer = int(np.setdiff1d(got["near"], [got["segment"]])[0])  # the person points at another one
            r = client.post("/api/train", json={"scene": 0, "segment": answer, "text": text})  # as the page does
            assert r.status_code == 200
            assert interaction.learner.wait(120) and interaction.learner.version == before + 1
            log = [json.loads(x) for x in (run / "page" / "log" / LOG_FILE).read_text().splitlines()]
            assert (log[-1]["text"], log[-1]["segment"]) == (" ".join(text.split()), answer)
    finally:
        interaction.learner.stop()
