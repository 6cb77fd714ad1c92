"""TensorBoard logging of training: scalars per epoch, parses of sample utterances as text, scenes with predicted
denotations drawn as images, and the final metrics as an hparams entry (so the runs of a sweep line up)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch.utils.tensorboard import SummaryWriter

from lsp_torch.learning.data import Instance
from lsp_torch.learning.model import LSPModel
from lsp_torch.perception.draw import draw_boxes
from lsp_torch.perception.scene import PerceivedScene, read_image

__all__ = ["TensorBoardLogger", "SCALARS", "draw_denotation"]

#: Scalar names as written to TensorBoard, defined once (the trainer's metric keys map onto them).
SCALARS = {
    "hinge": "loss/hinge",
    "train_accuracy": "accuracy/train",
    "heldout_accuracy": "accuracy/heldout",
    "integral_rate": "inference/lp_integral_rate",
    "milp_fallbacks": "inference/milp_fallbacks",
    "presupposition_relaxed": "inference/presupposition_relaxed",
    "gold_infeasible": "inference/gold_infeasible",
    "solve_seconds": "inference/solve_seconds",
    "pruned": "inference/candidates_pruned",
    "unrelaxed": "inference/candidates_unrelaxed",
    "epoch_seconds": "time/epoch_seconds",
    "peak_rss_mb": "resources/peak_rss_mb",
}


def draw_denotation(
    image_bgr: np.ndarray, scene: PerceivedScene, predicted: Sequence[int], target: int | None
) -> np.ndarray:
    """The scene with every segment's box, the target's in blue and the predicted denotation in green (RGB)."""
    marked = [] if target is None else [target]
    return draw_boxes(image_bgr, [s.box for s in scene.segments], list(predicted), marked)[:, :, ::-1].copy()


class TensorBoardLogger:
    """Writes one fold's training curves and samples under ``log_dir``."""

    def __init__(
        self,
        log_dir: Path,
        samples: Sequence[Instance] = (),
        scenes: dict[str, PerceivedScene] | None = None,
        images: dict[str, Path] | None = None,
        image_every: int = 0,
    ) -> None:
        self.writer = SummaryWriter(str(log_dir))
        self.samples = list(samples)
        self.scenes = scenes or {}
        self.images = images or {}
        self.image_every = image_every

    def epoch(self, epoch: int, metrics: dict[str, float], model: LSPModel) -> None:
        for key, tag in SCALARS.items():
            if key in metrics:
                self.writer.add_scalar(tag, metrics[key], epoch + 1)
        if self.samples:
            lines = []
            with torch.no_grad():
                for inst in self.samples:
                    cands = model.candidates(inst.tokens, 1)
                    best = str(cands[0].parse.term) if cands else "(no parse)"
                    lines.append(f"| {inst.text} | `{best}` |")
            self.writer.add_text("parses", "| utterance | best parse |\n|---|---|\n" + "\n".join(lines), epoch + 1)
        self.writer.flush()

    def denotations(self, model: LSPModel, instances: Sequence[Instance], step: int) -> None:
        """Images of held-out scenes with the predicted denotation drawn."""
        for n, inst in enumerate(instances):
            scene = self.scenes.get(inst.scene_id)
            path = self.images.get(inst.scene_id)
            if scene is None or path is None:
                continue
            d = model.predict(inst.tokens, scene.features)
            pred = d.referents if d is not None else []
            img = draw_denotation(read_image(path), scene, pred, inst.target)
            self.writer.add_image(f"denotation/{n}_{inst.scene_id}", img, step, dataformats="HWC")
            self.writer.add_text(
                f"denotation/{n}_{inst.scene_id}", f"{inst.text} → {pred} (target {inst.target})", step
            )

    def hparams(self, hparams: dict, metrics: dict[str, float]) -> None:
        self.writer.add_hparams(hparams, metrics, run_name=".")

    def close(self) -> None:
        self.writer.close()
