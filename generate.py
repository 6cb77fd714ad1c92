"""Describe an object: ``python generate.py run_dir=RUN scene=S target=T`` or ``... image=FILE x=X y=Y``."""

from __future__ import annotations

import logging
import sys

import hydra
from omegaconf import DictConfig

from lsp_torch.config import register_resolvers, resolve_path
from lsp_torch.data.corpus import CorpusError
from lsp_torch.evaluation.generation import generation_settings
from lsp_torch.generation.runs import GenerationRequestError, RunGenerator

register_resolvers()
log = logging.getLogger("generate")


@hydra.main(config_path="conf", config_name="generate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    try:
        runs = RunGenerator(resolve_path(cfg.run_dir), generation_settings(cfg), cfg.solver)
        if cfg.image is not None:
            if cfg.x is None or cfg.y is None:
                raise GenerationRequestError("image= needs the point: x=X y=Y")
            desc, seg = runs.describe_image(resolve_path(cfg.image), float(cfg.x), float(cfg.y), int(cfg.fold))
            where = f"segment {seg} of {cfg.image} (fold {cfg.fold})"
        else:
            if cfg.scene is None or cfg.target is None:
                raise GenerationRequestError("give scene=S target=T, or image=FILE x=X y=Y")
            desc, fold, seg = runs.describe_scene(str(cfg.scene), str(cfg.target))
            where = f"scene {cfg.scene}, {cfg.target} (segment {seg}; model of fold {fold})"
    except (GenerationRequestError, CorpusError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    if desc is None:
        print(f"{where}: no description found that the model resolves to this object", file=sys.stderr)
        sys.exit(1)
    log.info("%s: %s (LM log-probability %.2f, unique: %s)", where, desc.text, desc.logprob, desc.unique)
    print(desc.text)


if __name__ == "__main__":
    main()
