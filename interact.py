"""The interactive system: ``python interact.py [run_dir=RUN] [port=8000]``, then open http://127.0.0.1:8000."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from lsp_torch.config import register_resolvers

register_resolvers()


@hydra.main(config_path="conf", config_name="interact", version_base="1.3")
def main(cfg: DictConfig) -> None:
    import uvicorn

    from lsp_torch.interactive.app import build_interaction, create_app

    interaction = build_interaction(cfg)
    print(f"lsp_torch interactive: http://{cfg.host}:{cfg.port}/ ({len(interaction.source)} scenes, "
          f"log in {cfg.log_dir})", flush=True)  # fmt: skip
    try:
        uvicorn.run(create_app(interaction), host=cfg.host, port=int(cfg.port), log_level="warning")
    finally:
        interaction.learner.stop()


if __name__ == "__main__":
    main()
