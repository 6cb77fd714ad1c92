"""Evaluate: ``python evaluate.py task=perception|oracle data=gre3d3 report_path=F``."""

from __future__ import annotations

import logging
import sys

import hydra
from omegaconf import DictConfig

from lsp_torch.config import register_resolvers, resolve_path
from lsp_torch.data.corpus import CorpusError
from lsp_torch.evaluation.report import format_table, write_report
from lsp_torch.evaluation.tasks import run_task
from lsp_torch.experiment import RunMismatchError

register_resolvers()
log = logging.getLogger("evaluate")


@hydra.main(config_path="conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    try:
        report = run_task(cfg)
    except (CorpusError, RunMismatchError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
    print(format_table(report))
    if cfg.report_path:
        path = resolve_path(cfg.report_path)
        write_report(report, path)
        log.info("report written to %s", path)


if __name__ == "__main__":
    main()
