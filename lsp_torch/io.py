"""Atomic file writes: a crash mid-write leaves the old file, never half of a new one.

Write guards (``register_write_guard``) run before each file is put in place; a worker whose parent is gone
uses one to stop before it changes anything (``run_folder.watch_parent``).
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

__all__ = ["atomic_write_text", "atomic_write_json", "atomic_torch_save", "register_write_guard"]

_GUARDS: list[Callable[[], None]] = []


def register_write_guard(guard: Callable[[], None]) -> None:
    """Run ``guard`` before every atomic write of this process; it raises to stop the write."""
    _GUARDS.append(guard)


def _atomic(path: Path, write: Any) -> None:
    path = Path(path)
    for guard in _GUARDS:
        guard()
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        for guard in _GUARDS:
            guard()
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_write_text(path: str | Path, text: str) -> None:
    _atomic(Path(path), lambda fh: fh.write(text.encode("utf-8")))


def atomic_write_json(path: str | Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, ensure_ascii=False, sort_keys=False) + "\n")


def atomic_torch_save(obj: Any, path: str | Path) -> None:
    _atomic(Path(path), lambda fh: torch.save(obj, fh))
