"""Ground a sentence: ``python ground.py run_dir=RUN scene=S text="..."`` or ``... image=FILE text="..."``."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import register_resolvers, resolve_path

register_resolvers()


@hydra.main(config_path="conf", config_name="ground", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from lsp_torch.errors import one_line_errors
    from lsp_torch.grounding import Grounder, draw_grounding
    from lsp_torch.io import atomic_write_json

    with one_line_errors():
        grounder = Grounder.from_run(resolve_path(cfg.run_dir), cfg.solver, float(cfg.margin))
        image = resolve_path(cfg.image) if cfg.image is not None else None
        depth = resolve_path(cfg.depth) if cfg.depth is not None else None
        intrinsics = OmegaConf.to_container(cfg.intrinsics) if cfg.intrinsics is not None else None
        scene = str(cfg.scene) if cfg.scene is not None else None
        fold = int(cfg.fold) if cfg.fold is not None else None
        got = grounder.ground(str(cfg.text), scene=scene, image=image, fold=fold, depth=depth,
                              intrinsics=intrinsics)  # type: ignore[arg-type]  # fmt: skip
        print(got.summary())
        if cfg.json:
            atomic_write_json(resolve_path(cfg.json), got.as_dict())
        if cfg.out:
            picture = image if image is not None else grounder.runs.corpus.scenes[scene].clean_image  # type: ignore[index]
            draw_grounding(picture, got, resolve_path(cfg.out))


if __name__ == "__main__":
    main()
