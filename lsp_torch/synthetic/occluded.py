"""A hard case for segmentation made from a corpus's own flat pictures: in each row of touching objects, an
object is slid sideways behind its neighbour until about half of it is hidden. Stars2's flat pictures show
every object whole; the held-out Stars2 pictures have objects standing behind others, and there the two
may come out as one segment.

``python -m lsp_torch.synthetic.occluded --corpus ../shared/data/stars2 --out .cache/stars2_occluded``, then
``python evaluate.py task=perception data=stars2 data.root=.cache/stars2_occluded``. The pictures (both folders
get the composited clean picture: the arrow is not redrawn) and ``scenes.json`` (boxes of the visible parts,
``visible_share``, the arrow tip moved with its object) change; the descriptions are copied as they are, so the
folder is for perception figures, not for training. The front object's anti-aliased rim is blended with the
object behind it rather than with the page (a light seam would be an outline no renderer draws).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np

from lsp_torch.io import atomic_write_json
from lsp_torch.perception.scene import read_image
from lsp_torch.perception.segmentation import SegmentationParams, background_mask
from lsp_torch.synthetic.corpus_copy import copy_main

__all__ = ["hide_behind", "occluded_corpus"]

HIDDEN = 0.6  # share of the moved object's width slid behind its neighbour
MAX_GAP = 20  # px between the boxes of neighbours in a row
MIN_ROW_OVERLAP = 0.6  # share of the shorter box's height two neighbours share


def _box_mask(shape: tuple[int, ...], bbox: list[int]) -> np.ndarray:
    x, y, w, h = bbox
    m = np.zeros(shape[:2], dtype=bool)
    m[max(y, 0) : y + h, max(x, 0) : x + w] = True
    return m


def _neighbours(a: dict, b: dict) -> bool:
    """``b`` stands just right of ``a`` in the same row."""
    (ax, ay, aw, ah), (bx, by, _, bh) = a["bbox"], b["bbox"]
    shared = min(ay + ah, by + bh) - max(ay, by)
    return 0 <= bx - (ax + aw) <= MAX_GAP and shared >= MIN_ROW_OVERLAP * min(ah, bh)


def hide_behind(image: np.ndarray, pixels: np.ndarray, front: np.ndarray, dx: int) -> tuple[np.ndarray, np.ndarray]:
    """The picture with the object at ``pixels`` moved ``dx`` px sideways and drawn behind ``front`` (the
    uncovered place filled with the background colour), and the mask of its visible pixels."""
    out = image.copy()
    page = np.median(image[~pixels & ~front].reshape(-1, 3), axis=0).astype(image.dtype)
    out[pixels] = page
    moved = np.zeros_like(pixels)
    src = np.zeros_like(image)
    if dx < 0:
        moved[:, :dx] = pixels[:, -dx:]
        src[:, :dx] = image[:, -dx:]
    else:
        moved[:, dx:] = pixels[:, : pixels.shape[1] - dx]
        src[:, dx:] = image[:, : image.shape[1] - dx]
    visible = moved & ~front
    out[visible] = src[visible]
    # The front object's anti-aliased rim was blended with the page: blend it with the object behind instead,
    # or a light seam would outline the front object where a renderer draws none.
    rim = front & moved
    if rim.any():
        interior = cv2.erode(front.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
        if interior.any():
            _, nearest = cv2.distanceTransformWithLabels((~interior).astype(np.uint8), cv2.DIST_L2, 3,
                                                         labelType=cv2.DIST_LABEL_PIXEL)  # fmt: skip
            ys, xs = np.nonzero(interior)
            colour = np.zeros(image.shape, np.float32)
            colour[~interior] = image[ys, xs][nearest[~interior] - 1]
            colour[interior] = image[interior]
            f, w = image.astype(np.float32), page.astype(np.float32)
            gap = (w - colour).sum(axis=2)  # how far the front object's own colour lies from the page's
            alpha = np.clip(np.where(gap > 30, (w - f).sum(axis=2) / np.maximum(gap, 1e-6), 1.0), 0.0, 1.0)
            blended = f + (1 - alpha)[..., None] * (src.astype(np.float32) - w)
            out[rim] = np.clip(blended[rim], 0, 255).astype(image.dtype)
    return out, visible


def occluded_corpus(source: Path, out: Path) -> dict[str, int]:
    """Write the occluded copy of the corpus folder ``source`` to ``out``; counts of scenes and of objects moved."""
    data = json.loads((source / "scenes.json").read_text(encoding="utf-8"))
    (out / "stimuli_clean").mkdir(parents=True, exist_ok=True)
    (out / "stimuli").mkdir(parents=True, exist_ok=True)
    params = SegmentationParams()
    moved_count = 0
    for sid, s in data["scenes"].items():
        stem = Path(str(s.get("image", sid))).stem
        image = read_image(source / "stimuli_clean" / f"{stem}.png")
        fg = ~background_mask(cv2.cvtColor(image, cv2.COLOR_BGR2LAB).astype(np.float32), params)
        objects = sorted(s["objects"], key=lambda o: o["bbox"][0])
        pixels = {o["id"]: fg & _box_mask(image.shape, o["bbox"]) for o in objects}
        used: set[str] = set()
        for a in objects:
            for b in objects:
                if a["id"] in used or b["id"] in used or not _neighbours(a, b):
                    continue
                x, _, w, _ = b["bbox"]
                dx = -int(round(x - (a["bbox"][0] + a["bbox"][2]) + HIDDEN * w))
                image, visible = hide_behind(image, pixels[b["id"]], pixels[a["id"]], dx)
                if not visible.any():
                    continue
                ys, xs = np.nonzero(visible)
                tip = s.get("arrow_tip")
                bx, by, bw, bh = b["bbox"]
                if tip is not None and bx <= tip[0] < bx + bw and by <= tip[1] < by + bh:
                    s["arrow_tip"] = [int(tip[0] + dx), int(tip[1])]
                b["visible_share"] = round(float(visible.sum()) / max(int(pixels[b["id"]].sum()), 1), 3)
                b["bbox"] = [int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)]
                pixels[b["id"]] = visible
                used |= {a["id"], b["id"]}
                moved_count += 1
        cv2.imwrite(str(out / "stimuli_clean" / f"{stem}.png"), image)
        cv2.imwrite(str(out / "stimuli" / str(s.get("image", f"{stem}.png"))), image)
    atomic_write_json(out / "scenes.json", data)
    for name in ("descriptions.csv", "gold_lexicon.json"):
        if (source / name).is_file():
            shutil.copyfile(source / name, out / name)
    return {"scenes": len(data["scenes"]), "moved": moved_count}


def main() -> None:
    copy_main(__doc__, occluded_corpus, lambda c: f"{c['scenes']} scenes, {c['moved']} objects slid behind another")


if __name__ == "__main__":
    main()
