"""A finished training run, for the commands that use its models: fold models loaded lazily, the fold that held
each corpus scene out, and perception of pictures outside the corpus with the run's own settings."""

from __future__ import annotations

from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import perceiver_from_cfg
from lsp_torch.data.corpus import Scene
from lsp_torch.errors import InputError
from lsp_torch.experiment import MODEL_FILE, load_fold_model, prepare
from lsp_torch.learning.model import LSPModel
from lsp_torch.perception.scene import PerceivedScene, read_image

__all__ = ["RunModels", "RunRequestError"]


class RunRequestError(InputError):
    """A run, fold, scene, object or picture the request names that does not exist; the message says which."""


class RunModels:
    """A run folder's fold models with the corpus, perception and folds they were trained with."""

    def __init__(self, run_dir: str | Path, solver: str = "lp") -> None:
        self.run_dir = Path(run_dir)
        self.solver = solver
        files = sorted(self.run_dir.glob(f"fold*/{MODEL_FILE}"), key=lambda p: int(p.parent.name[4:]))
        if not files:
            raise RunRequestError(f"{self.run_dir}: no fold*/{MODEL_FILE} (train first: python train.py "
                                  f"run_dir={self.run_dir})")  # fmt: skip
        blobs = {int(p.parent.name[4:]): torch.load(p, weights_only=False) for p in files}
        self.cfg: DictConfig = OmegaConf.create(blobs[min(blobs)]["config"])
        self.corpus, self.perceived, self.folds = prepare(self.cfg)
        self.held_out = {i: set(b["test_scenes"]) for i, b in blobs.items()}
        self._models: dict[int, LSPModel] = {}

    def model(self, fold: int) -> LSPModel:
        if fold not in self.held_out:
            raise RunRequestError(f"{self.run_dir}: no fold {fold} (have {sorted(self.held_out)})")
        if fold not in self._models:
            self._models[fold] = load_fold_model(self.run_dir, fold, self.solver)[0]
        return self._models[fold]

    def fold_for_scene(self, scene_id: str) -> int:
        """The fold that held the scene out (the first fold when every fold trained on it)."""
        for index, scenes in sorted(self.held_out.items()):
            if scene_id in scenes:
                return index
        return min(self.held_out)

    def scene(self, scene_id: str) -> tuple[Scene, PerceivedScene]:
        if scene_id not in self.corpus.scenes:
            raise RunRequestError(f"{self.corpus.root}: no scene {scene_id!r}")
        return self.corpus.scenes[scene_id], self.perceived[scene_id]

    def perceive_image(self, image: str | Path, depth: str | Path | None = None,
                       intrinsics: dict | None = None) -> tuple[Scene, PerceivedScene]:  # fmt: skip
        """A picture outside the corpus (with its depth image and camera for RGB-D), segmented as the run was."""
        path = Path(image)
        if not path.is_file():
            raise RunRequestError(f"{path}: no such image")
        h, w = read_image(path).shape[:2]
        extra: dict = {}
        depth_path = None
        if depth is not None:
            depth_path = Path(depth)
            if not depth_path.is_file():
                raise RunRequestError(f"{depth_path}: no such depth image")
            if not intrinsics or not {"fx", "fy", "cx", "cy"} <= set(intrinsics):
                raise RunRequestError(f"{depth_path}: a depth image needs intrinsics with fx, fy, cx, cy")
            extra["camera"] = dict(intrinsics)
        scene = Scene(path.stem, path, path, w, h, None, None, "", (), (), depth_path, extra)
        cfg = self.cfg.copy()
        if cfg.segmentation.mode == "oracle":
            OmegaConf.update(cfg, "segmentation.mode", "auto")  # no annotation to take boxes from
        p = perceiver_from_cfg(cfg)(scene)
        if p.num_segments == 0:
            raise RunRequestError(f"{path}: segmentation found no objects")
        return scene, p
