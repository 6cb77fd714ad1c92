"""Segmentation quality against the annotation, and agreement of pointing with the annotated target.

Object recall and precision count one-to-one matches at IoU >= ``match_iou``; target recall is over
examples; examples whose target has no segment, or whose pointed-at segment is not the target's, are counted.
"""

from __future__ import annotations

from dataclasses import dataclass

from lsp_torch.data.corpus import Corpus
from lsp_torch.perception.scene import Perceiver

__all__ = ["PerceptionReport", "perception_report"]


@dataclass
class PerceptionReport:
    object_recall: float
    object_precision: float
    target_recall: float
    examples_without_target_segment: int
    pointing_agreement: float
    pointed_not_target: int
    scenes: int
    objects: int
    segments: int
    per_scene: list[dict]

    def as_report(self) -> dict:
        return {
            "segmentation": {
                "object_recall": self.object_recall,
                "object_precision": self.object_precision,
                "target_recall": self.target_recall,
                "examples_without_target_segment": self.examples_without_target_segment,
                "pointing_agreement": self.pointing_agreement,
                "pointed_not_target": self.pointed_not_target,
                "scenes": self.scenes,
                "objects": self.objects,
                "segments": self.segments,
            },
            "per_scene": self.per_scene,
        }


def perception_report(corpus: Corpus, perceiver: Perceiver) -> PerceptionReport:
    matched = objects = segments = 0
    per_scene = []
    perceived = {}
    for sid, scene in corpus.scenes.items():
        p = perceiver(scene)
        perceived[sid] = p
        matched += len(p.object_segment)
        objects += len(scene.objects)
        segments += p.num_segments
        per_scene.append(
            {"scene": sid, "objects": len(scene.objects), "segments": p.num_segments,
             "matched": len(p.object_segment), "pointed": p.pointed}
        )  # fmt: skip
    with_target = agree = 0
    for ex in corpus.examples:
        p = perceived[ex.scene_id]
        seg = p.segment_of(ex.target)
        if seg is not None:
            with_target += 1
            agree += p.pointed == seg
    n = max(len(corpus.examples), 1)
    return PerceptionReport(
        object_recall=matched / max(objects, 1),
        object_precision=matched / max(segments, 1),
        target_recall=with_target / n,
        examples_without_target_segment=len(corpus.examples) - with_target,
        pointing_agreement=agree / n,
        pointed_not_target=len(corpus.examples) - agree,
        scenes=len(corpus.scenes),
        objects=objects,
        segments=segments,
        per_scene=per_scene,
    )
