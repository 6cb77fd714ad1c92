"""The command line shared by the hard cases made from a corpus's own pictures (``same_colour``, ``occluded``):
read a corpus folder, write the altered copy, say what changed."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

__all__ = ["copy_main"]


def copy_main(doc: str, make: Callable[[Path, Path], dict[str, int]], say: Callable[[dict[str, int]], str]) -> None:
    """``--corpus DIR --out DIR``: run ``make(corpus, out)`` and print ``out: say(counts)``."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--corpus", required=True, type=Path, help="a corpus folder (scenes.json, stimuli_clean/, ...)")
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args()
    print(f"{args.out}: {say(make(args.corpus, args.out))}")
