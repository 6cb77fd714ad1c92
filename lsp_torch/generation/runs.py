"""Generation with the models of a training run: the fold that held a scene out, or any fold for new images."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from lsp_torch.data.corpus import Scene
from lsp_torch.generation.search import Description, GenerationSettings, Generator, fit_generator
from lsp_torch.learning.data import make_instances
from lsp_torch.perception.boxes import box_containing
from lsp_torch.perception.scene import PerceivedScene
from lsp_torch.runs import RunModels, RunRequestError

__all__ = ["RunGenerator"]


@dataclass
class _Fold:
    index: int
    generator: Generator
    test_scenes: set[str]


class RunGenerator:
    """A run's fold models (``RunModels``), each with the LM and vocabulary of its own training part; they infer
    with the generation settings' solver (the search's checks are most of their solves)."""

    def __init__(self, run_dir: str | Path, settings: GenerationSettings) -> None:
        self.runs = RunModels(run_dir, settings.solver)
        self.settings = settings
        self.corpus, self.perceived, self.folds = self.runs.corpus, self.runs.perceived, self.runs.folds
        self._loaded: dict[int, _Fold] = {}

    def fold(self, index: int) -> _Fold:
        if index not in self._loaded:
            model = self.runs.model(index)
            tokens = [i.tokens for i in make_instances(self.corpus, self.folds[index].train, self.perceived,
                                                       merge=False)]  # fmt: skip
            self._loaded[index] = _Fold(index, fit_generator(model, tokens, self.settings), self.runs.held_out[index])
        return self._loaded[index]

    def fold_for_scene(self, scene_id: str) -> int:
        return self.runs.fold_for_scene(scene_id)

    def describe_scene(self, scene_id: str, target: str) -> tuple[Description | None, int, int]:
        """(description, fold, segment) for an annotation id ("o1") or a segment index ("2")."""
        scene, p = self.runs.scene(scene_id)
        segment = self._segment(p, scene, target)
        index = self.fold_for_scene(scene_id)
        return self.fold(index).generator.describe(p.features, segment), index, segment

    @staticmethod
    def _segment(p: PerceivedScene, scene: Scene, target: str) -> int:
        if target.isdigit():
            seg = int(target)
            if not 0 <= seg < p.num_segments:
                raise RunRequestError(f"scene {scene.id} has {p.num_segments} segments, not {seg + 1}")
            return seg
        try:
            scene.object(target)
        except KeyError as e:
            raise RunRequestError(str(e.args[0])) from None
        seg = p.segment_of(target)
        if seg is None:
            raise RunRequestError(f"object {target} of scene {scene.id} has no segment")
        return seg

    def describe_image(self, image: str | Path, x: float, y: float, fold: int = 0) -> tuple[Description | None, int]:
        """The segment at (x, y) of an image outside any corpus, described with one fold's model."""
        _, p = self.runs.perceive_image(image)
        seg = box_containing((x, y), [s.box for s in p.segments])
        assert seg is not None
        return self.fold(fold).generator.describe(p.features, seg), seg
