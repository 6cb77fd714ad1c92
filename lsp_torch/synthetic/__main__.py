"""``python -m lsp_torch.synthetic --out DIR [--scenes N] [--seed S] [--workers W]``: write a synthetic corpus
with the settings of ``conf/data/synthetic.yaml`` (and these changes) to a folder of your choice."""

from __future__ import annotations

import argparse
import logging
from dataclasses import replace
from pathlib import Path

from omegaconf import OmegaConf

from lsp_torch.config import PROJECT_ROOT, generator_settings
from lsp_torch.synthetic.corpus import generate_corpus


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--scenes", type=int)
    ap.add_argument("--seed", type=int)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    g = generator_settings(OmegaConf.load(PROJECT_ROOT / "conf" / "data" / "synthetic.yaml"))
    g = replace(g, **{k: v for k, v in (("scenes", args.scenes), ("seed", args.seed)) if v is not None})
    root = generate_corpus(g, args.out, args.workers)
    print(f"{root}: {g.scenes} scenes, {g.scenes * g.descriptions_per_scene} descriptions")


if __name__ == "__main__":
    main()
