"""Generation with the models of a training run: the fold that held a scene out, or any fold for new images."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from lsp_torch.config import perceiver_from_cfg
from lsp_torch.data.corpus import Scene
from lsp_torch.errors import InputError
from lsp_torch.experiment import MODEL_FILE, load_fold_model, prepare
from lsp_torch.generation.search import Description, GenerationSettings, Generator, fit_generator
from lsp_torch.learning.data import make_instances
from lsp_torch.perception.boxes import box_containing
from lsp_torch.perception.scene import PerceivedScene, read_image

__all__ = ["RunGenerator", "GenerationRequestError"]


class GenerationRequestError(InputError):
    """A scene, target, fold or image that the run cannot describe; the message says which."""


@dataclass
class _Fold:
    index: int
    generator: Generator
    test_scenes: set[str]


class RunGenerator:
    """Loads a run's fold models lazily, each with the LM and vocabulary of its own training part."""

    def __init__(self, run_dir: str | Path, settings: GenerationSettings, solver: str = "lp") -> None:
        self.run_dir = Path(run_dir)
        self.settings = settings
        self.solver = solver
        self.fold_files = sorted(self.run_dir.glob(f"fold*/{MODEL_FILE}"), key=lambda p: int(p.parent.name[4:]))
        if not self.fold_files:
            raise GenerationRequestError(f"{self.run_dir}: no fold*/{MODEL_FILE} (train first: python train.py "
                                         f"run_dir={self.run_dir})")  # fmt: skip
        blob = torch.load(self.fold_files[0], weights_only=False)
        self.cfg: DictConfig = OmegaConf.create(blob["config"])
        self.corpus, self.perceived, self.folds = prepare(self.cfg)
        self._loaded: dict[int, _Fold] = {}
        self._held_out = {int(p.parent.name[4:]): set(torch.load(p, weights_only=False)["test_scenes"])
                          for p in self.fold_files}  # fmt: skip

    def fold(self, index: int) -> _Fold:
        if index not in self._held_out:
            raise GenerationRequestError(f"{self.run_dir}: no fold {index} (have {sorted(self._held_out)})")
        if index not in self._loaded:
            model, _ = load_fold_model(self.run_dir, index, self.solver)
            tokens = [i.tokens for i in make_instances(self.corpus, self.folds[index].train, self.perceived,
                                                       merge=False)]  # fmt: skip
            self._loaded[index] = _Fold(index, fit_generator(model, tokens, self.settings), self._held_out[index])
        return self._loaded[index]

    def fold_for_scene(self, scene_id: str) -> int:
        """The fold that held the scene out (the first fold when every fold trained on it)."""
        for index, scenes in sorted(self._held_out.items()):
            if scene_id in scenes:
                return index
        return min(self._held_out)

    def describe_scene(self, scene_id: str, target: str) -> tuple[Description | None, int, int]:
        """(description, fold, segment) for an annotation id ("o1") or a segment index ("2")."""
        if scene_id not in self.corpus.scenes:
            raise GenerationRequestError(f"{self.corpus.root}: no scene {scene_id!r}")
        p = self.perceived[scene_id]
        segment = self._segment(p, self.corpus.scenes[scene_id], target)
        index = self.fold_for_scene(scene_id)
        return self.fold(index).generator.describe(p.features, segment), index, segment

    @staticmethod
    def _segment(p: PerceivedScene, scene: Scene, target: str) -> int:
        if target.isdigit():
            seg = int(target)
            if not 0 <= seg < p.num_segments:
                raise GenerationRequestError(f"scene {scene.id} has {p.num_segments} segments, not {seg + 1}")
            return seg
        try:
            scene.object(target)
        except KeyError as e:
            raise GenerationRequestError(str(e.args[0])) from None
        seg = p.segment_of(target)
        if seg is None:
            raise GenerationRequestError(f"object {target} of scene {scene.id} has no segment")
        return seg

    def describe_image(self, image: str | Path, x: float, y: float, fold: int = 0) -> tuple[Description | None, int]:
        """The segment at (x, y) of an image outside any corpus, described with one fold's model."""
        path = Path(image)
        h, w = read_image(path).shape[:2]
        scene = Scene(path.stem, path, path, w, h, (x, y), None, "", (), ())
        cfg = self.cfg.copy()
        if cfg.segmentation.mode == "oracle":
            OmegaConf.update(cfg, "segmentation.mode", "auto")  # no annotation to take boxes from
        p = perceiver_from_cfg(cfg)(scene)
        if p.num_segments == 0:
            raise GenerationRequestError(f"{path}: segmentation found no objects")
        seg = box_containing((x, y), [s.box for s in p.segments])
        assert seg is not None
        return self.fold(fold).generator.describe(p.features, seg), seg
