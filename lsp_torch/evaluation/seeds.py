"""One evaluation over several seeds: each seed's report, and the mean and standard deviation of every figure.

A seed draws the initial weights and which scene groups share a fold, so a figure from one seed says little
beside its spread. ``python evaluate.py ... seeds=[0,1,2]`` runs the task once per seed on
``<run_dir>/seed<S>`` (trained there first where the task trains) and reports the per-seed figures with
``mean`` and ``sd`` (the sample standard deviation) at every numeric leaf.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import resolve_path
from lsp_torch.errors import ConfigError

__all__ = ["over_seeds", "summarise"]


def _leaves(report: Any, prefix: tuple = ()) -> dict[tuple, float]:
    out: dict[tuple, float] = {}
    if isinstance(report, dict):
        for k, v in report.items():
            out.update(_leaves(v, (*prefix, k)))
    elif isinstance(report, (int, float)) and not isinstance(report, bool):
        out[prefix] = float(report)
    return out


def _nest(flat: dict[tuple, Any]) -> dict[str, Any]:
    root: dict[str, Any] = {}
    for path, value in flat.items():
        node = root
        for k in path[:-1]:
            node = node.setdefault(str(k), {})
        node[str(path[-1])] = value
    return root


def summarise(reports: list[dict[str, Any]]) -> dict[str, Any]:
    """``{"mean": ..., "sd": ...}`` over the numeric leaves every report has (lists and text are left out)."""
    leaves = [_leaves(r) for r in reports]
    common = [k for k in leaves[0] if all(k in lv for lv in leaves[1:])]
    values = {k: np.array([lv[k] for lv in leaves]) for k in common}
    return {
        "mean": _nest({k: float(v.mean()) for k, v in values.items()}),
        "sd": _nest({k: float(v.std(ddof=1)) if len(v) > 1 else 0.0 for k, v in values.items()}),
    }


def over_seeds(cfg: DictConfig, run: Callable[[DictConfig], dict[str, Any]]) -> dict[str, Any]:
    """``run`` once per seed of ``cfg.seeds`` (each on its own run folder), with the summary across seeds."""
    seeds = list(cfg.seeds)
    if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds):
        raise ConfigError(f"seeds={seeds}: must be a list of seeds (integers >= 0), e.g. seeds=[0,1,2]")
    base = resolve_path(cfg.run_dir) if cfg.get("run_dir") else resolve_path(cfg.paths.output_dir) / cfg.task.name
    per_seed = {}
    for seed in seeds:
        one = cfg.copy()
        OmegaConf.update(one, "seed", seed)
        OmegaConf.update(one, "seeds", None)
        OmegaConf.update(one, "run_dir", str(Path(base) / f"seed{seed}"))
        per_seed[str(seed)] = run(one)
    return {"seeds": seeds, **summarise(list(per_seed.values())), "per_seed": per_seed}
