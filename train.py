"""Train and cross-validate: ``python train.py`` (or ``-m model=lsp,lsp_det seed=0,1,2`` for a sweep)."""

from __future__ import annotations

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from lsp_torch.config import register_resolvers

register_resolvers()


@hydra.main(config_path="conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    from lsp_torch.errors import one_line_errors
    from lsp_torch.experiment import METRIC, train

    run_dir = cfg.run_dir or HydraConfig.get().runtime.output_dir
    with one_line_errors():
        return float(train(cfg, run_dir)[METRIC])


if __name__ == "__main__":
    main()
