"""A training run's folder: which saved folds may be reused, one writer at a time, workers that die with it.

- A fold's saved model or checkpoint is reused only when the resolved config that decides it (everything but
  where things go, how progress is shown and how many processes run) equals the one asked for; otherwise
  ``RunFolderError`` names the first differing key and the two ways out.
- ``WriterLock`` holds an exclusive lock on ``<run>/.writer.lock`` for the whole run, so a second run on the
  same folder stops with one line instead of interleaving its files; the kernel drops the lock with the process.
- ``watch_parent`` makes a fold worker exit as soon as the process that started it is gone, and refuse any
  write after that, so a killed ``train.py`` leaves its folder as it was.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import threading
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from lsp_torch.errors import InputError
from lsp_torch.io import atomic_write_json, register_write_guard

__all__ = ["RunFolderError", "WriterLock", "flatten", "fingerprint", "first_difference", "check_fold", "record_fold",
           "clear_fold", "watch_parent"]  # fmt: skip

FINGERPRINT_FILE = "fingerprint.json"
LOCK_FILE = ".writer.lock"
#: Keys that do not change what a fold learns or reports: where files go, progress, processes, logging.
NOT_DECIDING = ("run_dir", "n_jobs", "torch_threads", "fold_subset", "paths", "logger", "trainer.progress",
                "trainer.resume",
                "trainer.eval_every",  # per-epoch curves only: the fold's model and its final report are the same
                "trainer.retrain",  # the name trainer.overwrite had before run folders were checked
                "trainer.overwrite", "data.generator.workers", "hparams_search", "experiment",
                "dev_splits")  # fmt: skip  (which inner splits a run holds out, not what fold i is: data/folds.py)
#: Keys whose values are paths, compared after resolving them (the same corpus seen from another folder).
PATH_KEYS = ("data.root", "data.gold_lexicon")
#: Keys added to the config after runs were saved, with the value that does what runs without them did: a
#: saved run that lacks one matches a config that holds this value.
ADDED_KEYS = {"model.soft_penalty": 1.0, "dev_folds": 0, "data.generator.scene.same_colour_stacks": 0.0,
              "segmentation.depth.ransac_points": 4000, "segmentation.depth.floor_snap": 0.02,
              "segmentation.depth.touch_px": 5, "segmentation.depth.behind_overlap": 0.7,
              "trainer.exclusivity.weight": 0.0, "trainer.exclusivity.margin": 1.0,
              "trainer.exclusivity.min_count": 5, "trainer.exclusivity.tolerance": 0.05,
              "trainer.exclusivity.function_share": 0.2, "trainer.knowledge_loss": 0.0,
              "trainer.explanation_labels.relations": 0.0, "trainer.explanation_labels.categories": 0.0,
              "trainer.explanation_labels.margin": 1.0, "trainer.explanation_labels.unlabelled": 0.1,
              "trainer.explanation_labels.referent_words": True, "trainer.explanation_labels.warmup": 0,
              "trainer.explanation_labels.presupposed": 0.0, "trainer.explanation_labels.relations_unruled": False,
              "trainer.shape_bias.ignore": [], "trainer.shape_bias.adjectives": [],
              "trainer.object_kind.weight": 0.0, "trainer.object_kind.margin": 1.0,
              "trainer.calibration.rounds": 0, "trainer.calibration.relations": True,
              "trainer.calibration.categories": True, "trainer.calibration.rule": "explained",
              "parser.locations": False,
              "trainer.l2_relations": None, "trainer.exclusivity.relations": 0.0,
              "data.generator.render.table_albedo": [0.62, 0.56, 0.47], "data.generator.render.depth": True,
              "features.mask_relations": False, "features.mask_contact_px": 3,
              "features.proximity_relations": False,
              # the stack split (session 13): RGB-D runs from before it saw same-coloured stacks as one segment
              "segmentation.depth.face_bin": 0.004, "segmentation.depth.face_min_px": 100,
              "segmentation.depth.face_peak": 4.0, "segmentation.depth.stack_inside": 0.5,
              "segmentation.depth.stack_min_width": 0.035, "segmentation.depth.face_degrees": 25.0,
              # flat grey faces (session 14): runs from before it grew grey regions without telling faces apart
              "segmentation.params.flat_step": 0.0, "segmentation.params.face_smooth": 0.25,
              "segmentation.params.band_width": 3.3, "segmentation.params.canny_low": 50,
              "segmentation.params.canny_high": 0, "segmentation.params.edge_inset": 5,
              "segmentation.params.edge_noise": 1.0, "segmentation.params.seam_step": 0.0,
              # junctions (session 15): rim pixels at concave silhouette turns linked regions before it
              "segmentation.params.junction_radius": 7, "segmentation.params.junction_share": 1.0}
#: Files of a fold that ``trainer.overwrite=true`` removes.
FOLD_FILES = ("model.pt", "checkpoint.pt", FINGERPRINT_FILE, "lexicon.json", "config.yaml")


class RunFolderError(InputError):
    """A run folder that holds another configuration's folds, or that another run is writing."""


def flatten(node: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested settings as dotted keys (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``)."""
    out: dict[str, Any] = {}
    for key, value in node.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def fingerprint(cfg: DictConfig | Mapping[str, Any]) -> dict[str, Any]:
    """The flattened resolved config that decides a fold, paths resolved."""
    container = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    flat = flatten(container)  # type: ignore[arg-type]
    keep = {}
    for key, value in flat.items():
        if any(key == k or key.startswith(k + ".") for k in NOT_DECIDING):
            continue
        if key in PATH_KEYS and value is not None:
            value = os.path.realpath(str(value))
        keep[key] = value
    return keep


def first_difference(saved: Mapping[str, Any], asked: Mapping[str, Any]) -> str | None:
    """``key: saved X, asked Y`` for the first key (in the asked config's order) whose values differ."""
    for key in [*asked, *(k for k in saved if k not in asked)]:
        a, s = asked.get(key, "<unset>"), saved.get(key, ADDED_KEYS.get(key, "<unset>"))
        if a != s:
            return f"{key}: saved {s!r}, asked {a!r}"
    return None


def _saved_fingerprint(fold_dir: Path) -> dict[str, Any] | None:
    path = fold_dir / FINGERPRINT_FILE
    if path.is_file():  # filtered again: a key may have stopped deciding since the fold was saved
        return fingerprint(json.loads(path.read_text()))
    model = fold_dir / "model.pt"
    if model.is_file():  # a run from before fingerprints: its model carries the resolved config
        import torch

        return fingerprint(torch.load(model, weights_only=False).get("config", {}))
    return None


#: What a resumed partial fold may change: its checkpoint after epoch k is the same whatever total was asked.
RESUMABLE = ("trainer.epochs",)


def check_fold(fold_dir: Path, cfg: DictConfig) -> None:
    """Refuse to reuse a fold folder whose saved model or checkpoint came from another deciding config."""
    finished = (fold_dir / "model.pt").is_file()
    if not finished and not (fold_dir / "checkpoint.pt").is_file():
        return
    saved, asked = _saved_fingerprint(fold_dir), fingerprint(cfg)
    if saved is not None and not finished and cfg.trainer.get("resume", False):
        saved = {**saved, **{k: asked[k] for k in RESUMABLE if k in asked}}
    diff = "no record of its config" if saved is None else first_difference(saved, asked)
    if diff is not None:
        raise RunFolderError(
            f"{fold_dir} holds a fold trained with another config ({diff}); "
            f"give another run_dir= or set trainer.overwrite=true to train it anew"
        )


def record_fold(fold_dir: Path, cfg: DictConfig) -> None:
    """Write the fold's fingerprint before anything else of it, so a partial fold is checked like a finished one."""
    fold_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_json(fold_dir / FINGERPRINT_FILE, fingerprint(cfg))


def clear_fold(run_dir: Path, fold: int) -> None:
    """Remove a fold's saved files and curves (``trainer.overwrite=true``)."""
    fold_dir = run_dir / f"fold{fold}"
    for name in FOLD_FILES:
        (fold_dir / name).unlink(missing_ok=True)
    shutil.rmtree(run_dir / "tensorboard" / f"fold{fold}", ignore_errors=True)


class WriterLock:
    """An exclusive, non-blocking lock on a run folder, held for as long as the run writes to it."""

    def __init__(self, run_dir: Path) -> None:
        self.path = Path(run_dir) / LOCK_FILE
        self._fd: int | None = None

    def __enter__(self) -> WriterLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "another process"
            os.close(fd)
            raise RunFolderError(f"{self.path.parent} is being written by another run (pid {holder}); "
                                 "wait for it or give another run_dir=") from None  # fmt: skip
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing drops the lock
            self._fd = None


_watched: set[int] = set()


def watch_parent(parent_pid: int, interval: float = 0.2) -> None:
    """In a worker: exit when ``parent_pid`` is no longer this process's parent, and write nothing after."""
    if parent_pid in _watched or parent_pid == os.getpid():
        return
    _watched.add(parent_pid)

    def alive() -> bool:
        return os.getppid() == parent_pid

    def guard() -> None:
        if not alive():
            raise RuntimeError(f"the run's parent process {parent_pid} is gone: nothing more is written")

    def loop() -> None:
        while alive():
            threading.Event().wait(interval)
        os._exit(3)

    register_write_guard(guard)
    threading.Thread(target=loop, name="parent-watchdog", daemon=True).start()

