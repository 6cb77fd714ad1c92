"""Segmentation quality against the annotation, and agreement of pointing with the annotated target.

Object recall and precision count one-to-one matches at IoU >= ``match_iou``; target recall is over
examples; examples whose target has no segment, or whose pointed-at segment is not the target's, are counted.
With skeleton tracks, ``pointing_accuracy`` is over the tracks that dwell on an object (the share that pick
the segment of the object meant), and ``no_dwell_silent`` over those that never do (the share that pick
nothing, as the 15-frame rule should).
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
    pointing_accuracy: float | None = None
    no_dwell_silent: float | None = None
    tracks: int = 0

    def as_report(self) -> dict:
        return {
            "segmentation": {
                "object_recall": self.object_recall,
                "object_precision": self.object_precision,
                "target_recall": self.target_recall,
                "examples_without_target_segment": self.examples_without_target_segment,
                "pointing_agreement": self.pointing_agreement,
                "pointed_not_target": self.pointed_not_target,
                "pointing_accuracy": self.pointing_accuracy,
                "no_dwell_silent": self.no_dwell_silent,
                "tracks": self.tracks,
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
    with_target = agree = dwell = dwell_right = idle = idle_silent = 0
    for ex in corpus.examples:
        p = perceived[ex.scene_id]
        seg = p.segment_of(ex.target)
        track = corpus.track(ex)
        pointed = p.pointed_by(track, ex.point)
        if track is not None and track.target is None:
            idle += 1
            idle_silent += pointed is None
        elif track is not None:
            dwell += 1
            meant = p.segment_of(track.target)
            dwell_right += meant is not None and pointed == meant
        if seg is not None:
            with_target += 1
            agree += pointed == seg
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
        pointing_accuracy=dwell_right / dwell if dwell else None,
        no_dwell_silent=idle_silent / idle if idle else None,
        tracks=dwell + idle,
    )
