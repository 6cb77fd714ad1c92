"""A hard case for segmentation made from a corpus's own renders: each object that stands on or in front of
another (``on-top-of``, ``in-front-of`` in the annotation) is recoloured to the colour of the object it stands
on or in front of, keeping its shading and outline. GRE3D3 has same-coloured cubes stacked and touching, but no
ball on a cube of its colour; the held-out corpus does, and colour merging joined them there.

``python -m lsp_torch.synthetic.same_colour --corpus ../shared/data/gre3d3 --out .cache/gre3d3_same_colour``,
then ``python evaluate.py task=perception data=gre3d3 data.root=.cache/gre3d3_same_colour``. Only the
pictures and ``scenes.json`` change; the descriptions are copied as they are (their colour words now describe
the original pictures), so the folder is for perception figures, not for training.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np

from lsp_torch.io import atomic_write_json
from lsp_torch.perception.scene import read_image
from lsp_torch.synthetic.corpus_copy import copy_main

__all__ = ["recolour", "same_colour_corpus", "RELATIONS"]

#: Relations whose first object is recoloured to the second's colour.
RELATIONS = ("on-top-of", "in-front-of")
HUE_WINDOW = 15  # OpenCV hue units (of 180): pixels this close to the object's hue are its own
MIN_SATURATION, MIN_VALUE = 80, 40  # of 255: colour pixels, not outlines or background


def _colour_pixels(hsv: np.ndarray, bbox: list[int]) -> np.ndarray:
    x, y, w, h = bbox
    box = np.zeros(hsv.shape[:2], dtype=bool)
    box[max(y, 0) : y + h, max(x, 0) : x + w] = True
    return box & (hsv[..., 1] > MIN_SATURATION) & (hsv[..., 2] > MIN_VALUE)


def recolour(image_bgr: np.ndarray, obj_bbox: list[int], to_bbox: list[int]) -> np.ndarray | None:
    """The picture with the object in ``obj_bbox`` given the hue of the object in ``to_bbox`` (saturation and
    brightness, so shading and outline, kept); ``None`` when either has no colour pixels."""
    hsv = cv2.cvtColor(image_bgr, cv2.COLOR_BGR2HSV)
    own = _colour_pixels(hsv, obj_bbox)
    other = _colour_pixels(hsv, to_bbox) & ~own
    if not own.any() or not other.any():
        return None
    hue = hsv[..., 0].astype(int)
    own_hue, other_hue = int(np.median(hue[own])), int(np.median(hue[other]))
    dist = np.abs(hue - own_hue)
    pixels = own & (np.minimum(dist, 180 - dist) < HUE_WINDOW)
    hsv[..., 0][pixels] = other_hue
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)


def same_colour_corpus(source: Path, out: Path) -> dict[str, int]:
    """Write the recoloured copy of the corpus folder ``source`` to ``out``; counts of scenes and of objects
    recoloured."""
    data = json.loads((source / "scenes.json").read_text(encoding="utf-8"))
    (out / "stimuli_clean").mkdir(parents=True, exist_ok=True)
    (out / "stimuli").mkdir(parents=True, exist_ok=True)
    changed = 0
    for sid, s in data["scenes"].items():
        stem = Path(str(s.get("image", sid))).stem
        image_name = str(s.get("image", f"{sid}.jpg"))
        clean, shown = read_image(source / "stimuli_clean" / f"{stem}.png"), read_image(source / "stimuli" / image_name)
        objects = {o["id"]: o for o in s["objects"]}
        for a, rel, b in s.get("relations", []):
            if rel not in RELATIONS or objects[a]["color"] == objects[b]["color"]:
                continue
            new_clean = recolour(clean, objects[a]["bbox"], objects[b]["bbox"])
            new_shown = recolour(shown, objects[a]["bbox"], objects[b]["bbox"]) if shown.shape == clean.shape else None
            if new_clean is None:
                continue
            clean, shown = new_clean, new_shown if new_shown is not None else shown
            objects[a]["color"] = objects[b]["color"]
            changed += 1
        cv2.imwrite(str(out / "stimuli_clean" / f"{stem}.png"), clean)
        cv2.imwrite(str(out / "stimuli" / image_name), shown)
    atomic_write_json(out / "scenes.json", data)
    shutil.copyfile(source / "descriptions.csv", out / "descriptions.csv")
    return {"scenes": len(data["scenes"]), "recoloured": changed}


def main() -> None:
    copy_main(__doc__, same_colour_corpus, lambda c: f"{c['scenes']} scenes, {c['recoloured']} objects recoloured")


if __name__ == "__main__":
    main()
