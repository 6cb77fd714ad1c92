"""Run folders: a fold is reused only under the config that made it, one writer at a time, and fold workers die
with a killed ``train.py`` without touching the folder."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from lsp_torch.config import PROJECT_ROOT
from lsp_torch.experiment import train
from lsp_torch.run_folder import RunFolderError, WriterLock, fingerprint, first_difference, flatten

CONF = str(PROJECT_ROOT / "conf")


def _cfg(overrides: list[str]):  # type: ignore[no-untyped-def]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("train", overrides=overrides)


def _base(small_corpus: Path, tmp_path: Path) -> list[str]:
    return ["trainer=fast", "folds=2", "fold_subset=[0]", "data=gre3d3", f"data.root={small_corpus}", "logger=none",
            f"paths.cache_dir={tmp_path / 'cache'}", "model.k_train=2", "model.k_test=2"]  # fmt: skip


def test_fingerprint_ignores_where_and_how_but_not_what(tmp_path: Path) -> None:
    a = fingerprint(_cfg(["data=gre3d3"]))
    assert a == fingerprint(_cfg(["data=gre3d3", "n_jobs=1", "trainer.progress=false", f"run_dir={tmp_path}",
                                  "logger=none", f"paths.output_dir={tmp_path}"]))  # fmt: skip
    assert first_difference(a, fingerprint(_cfg(["data=gre3d3", "model=lsp"]))).startswith("model.name")
    assert "trainer.lr: saved 0.1, asked 0.5" == first_difference(a, fingerprint(_cfg(["data=gre3d3",
                                                                                       "trainer.lr=0.5"])))


def test_a_key_added_since_a_run_was_saved_matches_only_the_value_that_does_what_the_run_did() -> None:
    asked = fingerprint(_cfg(["data=gre3d3"]))
    saved = {k: v for k, v in asked.items() if k != "model.soft_penalty"}  # a run saved before the key existed
    assert first_difference(saved, asked) is None
    other = fingerprint(_cfg(["data=gre3d3", "model.soft_penalty=2.0"]))
    assert first_difference(saved, other) == "model.soft_penalty: saved 1.0, asked 2.0"


def test_a_run_folder_of_another_config_is_refused_until_overwritten(small_corpus: Path, tmp_path: Path) -> None:
    base, run = _base(small_corpus, tmp_path), tmp_path / "run"
    first = train(_cfg(base), run)
    again = train(_cfg(base), run)  # the same config: the finished fold is loaded
    assert again["accuracy"] == first["accuracy"]
    stamp = (run / "fold0" / "model.pt").stat().st_mtime_ns
    with pytest.raises(RunFolderError, match=r"model\.name: saved 'lsp_det', asked 'lsp'.*trainer\.overwrite=true"):
        train(_cfg([*base, "model=lsp", "trainer.lr=0.5"]), run)
    assert (run / "fold0" / "model.pt").stat().st_mtime_ns == stamp  # refused before anything was written
    assert json.loads((run / "metrics.json").read_text())["model"] == "lsp_det"
    lsp = train(_cfg([*base, "model=lsp", "trainer.overwrite=true"]), run)
    assert lsp["model"] == "lsp" and json.loads((run / "metrics.json").read_text())["model"] == "lsp"
    assert json.loads((run / "fold0" / "fingerprint.json").read_text())["model.name"] == "lsp"


def test_a_fold_trained_without_per_epoch_evaluation_is_reused_when_it_is_asked_for(small_corpus: Path,
                                                                                       tmp_path: Path) -> None:
    """Per-epoch evaluation draws curves only: the fold's weights and report are those of a run without it, so a
    fold trained with ``trainer.eval_every=0`` (the fast setting for 15-object corpora) serves ``evaluate.py``."""
    import torch

    base = _base(small_corpus, tmp_path)
    quiet = train(_cfg([*base, "trainer.epochs=2", "trainer.eval_every=0"]), tmp_path / "quiet")
    curves = train(_cfg([*base, "trainer.epochs=2", "trainer.eval_every=1"]), tmp_path / "curves")
    a, b = (torch.load(tmp_path / r / "fold0" / "model.pt", weights_only=False) for r in ("quiet", "curves"))
    assert "heldout_accuracy" in b["history"][0] and "heldout_accuracy" not in a["history"][0]
    tensors = [(k, v) for k, v in flatten(a["model"]).items() if isinstance(v, torch.Tensor)]
    assert tensors and all(torch.equal(v, flatten(b["model"])[k]) for k, v in tensors)  # bit-identical weights
    assert {k: v for k, v in flatten(a["model"]).items() if not isinstance(v, torch.Tensor)} == {
        k: v for k, v in flatten(b["model"]).items() if not isinstance(v, torch.Tensor)}
    assert quiet["accuracy"] == curves["accuracy"]
    stamp = (tmp_path / "quiet" / "fold0" / "model.pt").stat().st_mtime_ns
    train(_cfg([*base, "trainer.epochs=2", "trainer.eval_every=1"]), tmp_path / "quiet")  # loaded, not refused
    assert (tmp_path / "quiet" / "fold0" / "model.pt").stat().st_mtime_ns == stamp
    saved = json.loads((tmp_path / "quiet" / "fold0" / "fingerprint.json").read_text())
    old = tmp_path / "quiet" / "fold0" / "fingerprint.json"  # as a fold saved before the key stopped deciding
    old.write_text(json.dumps({**saved, "trainer.eval_every": 0}))
    train(_cfg([*base, "trainer.epochs=2", "trainer.eval_every=1"]), tmp_path / "quiet")
    assert (tmp_path / "quiet" / "fold0" / "model.pt").stat().st_mtime_ns == stamp


def test_a_partial_fold_of_another_config_is_refused(small_corpus: Path, tmp_path: Path) -> None:
    base, run = _base(small_corpus, tmp_path), tmp_path / "run"
    train(_cfg(base), run)
    (run / "fold0" / "model.pt").unlink()  # as if killed after the checkpoint
    with pytest.raises(RunFolderError, match="trainer.l2"):
        train(_cfg([*base, "trainer.l2=0.01", "trainer.resume=true"]), run)


def test_a_second_writer_is_refused_in_one_line(small_corpus: Path, tmp_path: Path) -> None:
    run = tmp_path / "run"
    with WriterLock(run), pytest.raises(RunFolderError, match=f"being written by another run \\(pid {os.getpid()}\\)"):
        train(_cfg(_base(small_corpus, tmp_path)), run)
    assert not (run / "fold0").exists()


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = set(), [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


def _snapshot(root: Path) -> dict[str, int]:
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in root.rglob("*") if p.is_file()}


@pytest.mark.slow
def test_killing_train_kills_its_fold_workers_and_leaves_the_folder(small_corpus: Path, tmp_path: Path) -> None:
    run = tmp_path / "run"
    args = [a for a in _base(small_corpus, tmp_path) if not a.startswith(("trainer=", "fold_subset"))]
    proc = subprocess.Popen([sys.executable, "train.py", *args, "trainer.epochs=30", "trainer.progress=false",
                             "n_jobs=2", f"run_dir={run}"], cwd=PROJECT_ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.time() + 300
        while not all((run / f"fold{i}" / "checkpoint.pt").is_file() for i in (0, 1)):  # both workers training
            assert proc.poll() is None and time.time() < deadline, "train.py ended or never started its folds"
            time.sleep(0.2)
        workers = _descendants(proc.pid)
        assert workers, "no fold worker processes"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        before = _snapshot(run)
        time.sleep(5)
        alive = {p for p in workers if Path(f"/proc/{p}").exists() and "zombie" not in _state(p)}
        assert not alive, f"workers {alive} outlived their parent"
        assert _snapshot(run) == before
        assert not any(p.name.endswith(".tmp") for p in run.rglob("*"))
    finally:
        if proc.poll() is None:
            proc.kill()


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/status").read_text().split("State:")[1].split("\n")[0].lower()
    except (OSError, IndexError):
        return "zombie"
