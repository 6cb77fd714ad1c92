"""Evaluate: ``python evaluate.py task=perception|oracle data=gre3d3 report_path=F``."""

from __future__ import annotations

import logging

import hydra
from omegaconf import DictConfig

from lsp_torch.config import register_resolvers, resolve_path
from lsp_torch.errors import one_line_errors
from lsp_torch.evaluation.report import format_table, write_report
from lsp_torch.evaluation.tasks import run_task

register_resolvers()
log = logging.getLogger("evaluate")


@hydra.main(config_path="conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    with one_line_errors():
        report = run_task(cfg)
    print(format_table(report))
    if cfg.report_path:
        path = resolve_path(cfg.report_path)
        write_report(report, path)
        log.info("report written to %s", path)


if __name__ == "__main__":
    main()
