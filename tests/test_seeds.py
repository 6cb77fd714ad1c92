"""Reports over seeds: each seed on its own run folder, mean and sample sd at every numeric leaf."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from lsp_torch.config import PROJECT_ROOT
from lsp_torch.errors import ConfigError
from lsp_torch.evaluation.seeds import over_seeds, summarise


def test_summary_is_mean_and_sample_sd_of_numbers_only() -> None:
    reports = [{"t": {"a": 0.9, "n": 10, "per_fold": [1, 2]}, "name": "x", "ok": True},
               {"t": {"a": 0.7, "n": 10, "per_fold": [3, 4]}, "name": "y", "ok": False}]  # fmt: skip
    got = summarise(reports)
    assert got["mean"] == {"t": {"a": pytest.approx(0.8), "n": 10.0}}
    assert got["sd"]["t"]["a"] == pytest.approx(0.1414213, rel=1e-5) and got["sd"]["t"]["n"] == 0.0


def test_each_seed_runs_on_its_own_folder(tmp_path: Path) -> None:
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        cfg = compose("evaluate", overrides=["task=denotation", "seeds=[0,2]", f"run_dir={tmp_path}"])
    seen = []

    def run(one):  # type: ignore[no-untyped-def]
        seen.append((one.seed, one.run_dir, one.seeds))
        return {"acc": 0.5 + one.seed / 10}

    got = over_seeds(cfg, run)
    assert seen == [(0, str(tmp_path / "seed0"), None), (2, str(tmp_path / "seed2"), None)]
    assert got["seeds"] == [0, 2] and got["mean"]["acc"] == pytest.approx(0.6) and set(got["per_seed"]) == {"0", "2"}
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        bad = compose("evaluate", overrides=["task=denotation", "seeds=[0,x]"])
    with pytest.raises(ConfigError, match="seeds="):
        over_seeds(bad, run)
