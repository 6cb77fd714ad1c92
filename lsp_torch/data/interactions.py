"""The interaction log of ``interact.py``: written as people teach, read back as a corpus.

A log folder holds ``interactions.jsonl`` (one record per utterance, appended, flushed and fsynced before the
person gets a reply), and a copy of every scene used: ``stimuli_clean/<scene>.png`` (and ``depth/<scene>.png``
for RGB-D) with ``scenes/<scene>.json`` (size, camera, the segments' boxes at the time). ``load_interactions``
turns it into a :class:`Corpus`: a scene's objects are its segments (``s0``, ``s1``, ...), an example's target
is the segment the person pointed at and its pointing is the clicked pixel, so ``train.py data=interactions
data.root=LOG_DIR`` and ``evaluate.py`` read it like any corpus. Utterances answered with "nothing" are kept in
the log, marked ``discarded``, and left out of the corpus.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import threading
import time
import uuid
from pathlib import Path
from typing import Any

from lsp_torch.data.corpus import AnnotatedObject, Corpus, CorpusError, Example, Scene
from lsp_torch.io import atomic_write_json

__all__ = ["InteractionLog", "load_interactions", "LOG_FILE"]

log = logging.getLogger(__name__)
LOG_FILE = "interactions.jsonl"


def _read_records(path: Path) -> list[dict[str, Any]]:
    """Every complete record; a torn last line (a crash mid-write, never acknowledged) is dropped."""
    if not path.is_file():
        return []
    lines = path.read_bytes().split(b"\n")
    out = []
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError as e:
            if n >= len(lines) - 1:
                log.warning("%s line %d: incomplete last record dropped", path, n)
                break
            raise CorpusError(f"{path} line {n}: not a JSON record ({e})") from e
    return out


class InteractionLog:
    """Appends records durably (one writer, many threads) and keeps the scenes they refer to."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.path = self.root / LOG_FILE
        self._lock = threading.Lock()
        if self.path.is_file():
            data = self.path.read_bytes()
            if data and not data.endswith(b"\n"):  # a record torn by a crash: it was never acknowledged
                log.warning("%s: cutting off an incomplete last record", self.path)
                with self.path.open("r+b") as fh:
                    fh.truncate(data.rfind(b"\n") + 1)
                    fh.flush()
                    os.fsync(fh.fileno())
        records = _read_records(self.path)
        self._seq = max((int(r.get("seq", 0)) for r in records), default=0)

    def records(self) -> list[dict[str, Any]]:
        with self._lock:
            return _read_records(self.path)

    def append(self, record: dict[str, Any]) -> dict[str, Any]:
        """Write ``record`` with a sequence number and id; it is on disk when this returns."""
        with self._lock:
            self._seq += 1
            full = {"seq": self._seq, "id": uuid.uuid4().hex, "time": round(time.time(), 3), **record}
            line = (json.dumps(full, ensure_ascii=False) + "\n").encode("utf-8")
            with self.path.open("ab") as fh:
                fh.write(line)
                fh.flush()
                os.fsync(fh.fileno())
            return full

    def keep_scene(self, key: str, scene: Scene, boxes: list[tuple[int, int, int, int]]) -> None:
        """Copy a scene's images into the log folder the first time it is used."""
        meta = self.root / "scenes" / f"{key}.json"
        if meta.is_file():
            return
        with self._lock:
            if meta.is_file():
                return
            (self.root / "stimuli_clean").mkdir(exist_ok=True)
            shutil.copyfile(scene.clean_image, self.root / "stimuli_clean" / f"{key}.png")
            if scene.depth_image is not None:
                (self.root / "depth").mkdir(exist_ok=True)
                shutil.copyfile(scene.depth_image, self.root / "depth" / f"{key}.png")
            info = {"width": scene.width, "height": scene.height, "source": str(scene.clean_image),
                    "segments": [list(b) for b in boxes],
                    **{k: scene.extra[k] for k in ("camera", "user_depth") if k in scene.extra}}  # fmt: skip
            atomic_write_json(meta, info)


def load_interactions(root: str | Path) -> Corpus:
    """The examples of an interaction log folder as a corpus (see the module docstring)."""
    root = Path(root)
    if not (root / LOG_FILE).is_file():
        raise CorpusError(f"{root / LOG_FILE}: missing (is {root} an interaction log folder?)")
    scenes: dict[str, Scene] = {}
    for meta in sorted((root / "scenes").glob("*.json")):
        key = meta.stem
        try:
            info = json.loads(meta.read_text(encoding="utf-8"))
            objects = tuple(AnnotatedObject(f"s{k}", "", "", "", tuple(int(v) for v in box))  # type: ignore[arg-type]
                            for k, box in enumerate(info["segments"]))  # fmt: skip
            image = root / "stimuli_clean" / f"{key}.png"
            depth = root / "depth" / f"{key}.png"
            scenes[key] = Scene(key, image, image, int(info["width"]), int(info["height"]), None, None, key, objects,
                                (), depth if depth.is_file() else None,
                                {k: info[k] for k in ("camera", "user_depth") if k in info})  # fmt: skip
        except (KeyError, TypeError, ValueError) as e:
            raise CorpusError(f"{meta}: bad or missing field ({e!r})") from e
    examples = []
    for n, r in enumerate(_read_records(root / LOG_FILE), start=1):
        if r.get("discarded") or r.get("scene") not in scenes:
            continue
        point = r.get("point")
        examples.append(Example(row=n, scene_id=str(r["scene"]), participant=str(r.get("user", "web")),
                                text=str(r["text"]), target=f"s{int(r['segment'])}",
                                point=(float(point[0]), float(point[1])) if point else None))  # fmt: skip
    return Corpus(root=root, name=f"interactions-{root.name}", scenes=scenes, examples=examples, skipped=[])
