"""Describe an object: ``python generate.py run_dir=RUN scene=S target=T`` or ``... image=FILE x=X y=Y``."""

from __future__ import annotations

import logging
import sys

import hydra
from omegaconf import DictConfig

from lsp_torch.config import register_resolvers, resolve_path
from lsp_torch.errors import one_line_errors
from lsp_torch.evaluation.generation import generation_settings
from lsp_torch.generation.runs import RunGenerator
from lsp_torch.runs import RunRequestError

register_resolvers()
log = logging.getLogger("generate")


def _number(cfg: DictConfig, key: str) -> float:
    value = cfg[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RunRequestError(f"{key}={value!r}: must be a number")
    return float(value)


@hydra.main(config_path="conf", config_name="generate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    with one_line_errors():
        if cfg.image is not None:
            if cfg.x is None or cfg.y is None:
                raise RunRequestError("image= needs the point: x=X y=Y")
            x, y, fold = _number(cfg, "x"), _number(cfg, "y"), int(_number(cfg, "fold"))
        elif cfg.scene is None or cfg.target is None:
            raise RunRequestError("give scene=S target=T, or image=FILE x=X y=Y")
        runs = RunGenerator(resolve_path(cfg.run_dir), generation_settings(cfg))
        if cfg.image is not None:
            desc, seg = runs.describe_image(resolve_path(cfg.image), x, y, fold)
            where = f"segment {seg} of {cfg.image} (fold {cfg.fold})"
        else:
            desc, fold, seg = runs.describe_scene(str(cfg.scene), str(cfg.target))
            where = f"scene {cfg.scene}, {cfg.target} (segment {seg}; model of fold {fold})"
    if desc is None:
        print(f"{where}: no description found that the model resolves to this object", file=sys.stderr)
        sys.exit(1)
    log.info("%s: %s (LM log-probability %.2f, unique: %s)", where, desc.text, desc.logprob, desc.unique)
    print(desc.text)


if __name__ == "__main__":
    main()
