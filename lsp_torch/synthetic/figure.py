"""``python -m lsp_torch.synthetic.figure --out docs/images/synthetic_scenes.png``: what the camera sees.

For a few generated scenes: the colour image with the RGB-D segments' boxes (white; the one pointed at in red,
with the elbow-hand ray of the gesture drawn down to the table), the utterance, and the depth image below.
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
from omegaconf import OmegaConf

from lsp_torch.config import PROJECT_ROOT, generator_settings
from lsp_torch.data.corpus import load_corpus
from lsp_torch.perception.scene import Perceiver, read_image
from lsp_torch.synthetic.camera import Camera
from lsp_torch.synthetic.corpus import generate_corpus


def _panel(corpus, perceiver: Perceiver, sid: str) -> np.ndarray:  # type: ignore[no-untyped-def]
    scene = corpus.scenes[sid]
    p = perceiver(scene)
    example = next(e for e in corpus.examples if e.scene_id == sid and corpus.track(e).target is not None)
    track = corpus.track(example)
    pointed = p.pointed_by(track)
    img = read_image(scene.clean_image).copy()
    cam = scene.extra["camera"]
    camera = Camera(cam["width"], cam["height"], cam["fx"], cam["fy"], cam["cx"], cam["cy"], (0, 0, 0),
                    ((1, 0, 0), (0, 1, 0), (0, 0, 1)))  # fmt: skip
    for k, seg in enumerate(p.segments):
        x, y, w, h = seg.box
        colour = (0, 0, 230) if k == pointed else (255, 255, 255)
        cv2.rectangle(img, (x, y), (x + w - 1, y + h - 1), colour, 1)
    if track is not None:
        f = len(track.hand) // 2  # a frame of the dwell
        d = track.hand[f] - track.elbow[f]
        pts = [track.hand[f] + d * s for s in np.linspace(0, 6.0, 120)]
        above = [q for q in pts if p.frame is not None and p.frame.to_table(q)[1] > 0 and q[2] > 0.2]
        uv = [camera.project(q) for q in above]
        for a, b in zip(uv, uv[1:], strict=False):
            cv2.line(img, tuple(int(v) for v in a), tuple(int(v) for v in b), (0, 0, 230), 1, cv2.LINE_AA)
    cv2.putText(img, example.text[:48], (4, img.shape[0] - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (20, 20, 20), 1,
                cv2.LINE_AA)  # fmt: skip
    depth = cv2.imread(str(scene.depth_image), cv2.IMREAD_UNCHANGED).astype(np.float32)
    depth = np.clip((depth - 400.0) / (2600.0 - 400.0), 0, 1)
    depth = cv2.applyColorMap((255 * (1 - depth)).astype(np.uint8), cv2.COLORMAP_VIRIDIS)
    return np.concatenate([img, depth], axis=0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=PROJECT_ROOT / "docs" / "images" / "synthetic_scenes.png")
    ap.add_argument("--scenes", default="2,5,9")
    args = ap.parse_args()
    ids = args.scenes.split(",")
    g = generator_settings(OmegaConf.load(PROJECT_ROOT / "conf" / "data" / "synthetic.yaml"))
    with tempfile.TemporaryDirectory() as tmp:
        root = generate_corpus(replace(g, scenes=max(int(i) for i in ids)), Path(tmp) / "c", progress=False)
        corpus = load_corpus(root)
        panels = [_panel(corpus, Perceiver(), sid) for sid in ids]
    sep = np.full((panels[0].shape[0], 4, 3), 255, np.uint8)
    row = [x for p in panels for x in (p, sep)][:-1]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), np.concatenate(row, axis=1))
    print(args.out)


if __name__ == "__main__":
    main()
