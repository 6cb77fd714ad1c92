"""Printing reports as readable tables and writing them as JSON."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from lsp_torch.io import atomic_write_json

__all__ = ["format_table", "write_report"]


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4f}"
    return str(v)


def format_table(report: dict, skip: tuple[str, ...] = ("per_scene", "failures", "descriptions", "config")) -> str:
    """The scalar entries of a (nested) report as aligned ``section  metric  value`` rows."""
    rows: list[tuple[str, str, str]] = []

    def walk(prefix: str, d: dict) -> None:
        for k, v in d.items():
            if k in skip:
                continue
            if isinstance(v, dict):
                walk(f"{prefix}{k}." if prefix else f"{k}.", v)
            elif not isinstance(v, list):
                section, _, _ = prefix.partition(".")
                rows.append((section, f"{prefix[len(section) + 1 :]}{k}", _fmt(v)))

    walk("", report)
    if not rows:
        return ""
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    return "\n".join(f"{a:<{w0}}  {b:<{w1}}  {c}" for a, b, c in rows)


def write_report(report: dict, path: str | Path | None) -> None:
    if path:
        atomic_write_json(path, report)
