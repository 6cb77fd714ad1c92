"""Synthetic corpus: generation speed, determinism, RGB-D segmentation and pointing (issue 3).

    python benchmarks/synthetic.py --out outputs/bench_synthetic.json [--scenes 1000] [--eval-scenes 200]

Generates ``--scenes`` scenes with their descriptions and tracks (settings of ``conf/data/synthetic.yaml``,
2 worker processes) and times it; regenerates the first 50 scenes in one process and compares every file of
theirs byte for byte; then segments the first ``--eval-scenes`` scenes in RGB-D and, as the baseline, with the
RGB segmenter on the same images, and casts every track's pointing gesture.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from omegaconf import OmegaConf  # noqa: E402

from lsp_torch.config import generator_settings  # noqa: E402
from lsp_torch.data.corpus import load_corpus  # noqa: E402
from lsp_torch.evaluation.perception_report import perception_report  # noqa: E402
from lsp_torch.io import atomic_write_json  # noqa: E402
from lsp_torch.perception.boxes import match_boxes  # noqa: E402
from lsp_torch.perception.scene import Perceiver, read_image  # noqa: E402
from lsp_torch.perception.segmentation import segment_rgb  # noqa: E402
from lsp_torch.synthetic.corpus import generate_corpus  # noqa: E402

TARGET_SECONDS = 60.0


def _subset(corpus, n):  # type: ignore[no-untyped-def]
    keep = {str(i + 1) for i in range(n)}
    corpus.scenes = {k: v for k, v in corpus.scenes.items() if k in keep}
    corpus.examples = [e for e in corpus.examples if e.scene_id in keep]
    return corpus


def _same_files(a: Path, b: Path, n: int) -> tuple[int, int]:
    same = total = 0
    for folder in ("stimuli", "stimuli_clean", "depth"):
        for i in range(n):
            total += 1
            same += (a / folder / f"{i + 1}.png").read_bytes() == (b / folder / f"{i + 1}.png").read_bytes()
    sa, sb = json.loads((a / "scenes.json").read_text()), json.loads((b / "scenes.json").read_text())
    for i in range(n):
        total += 1
        same += sa["scenes"][str(i + 1)] == sb["scenes"][str(i + 1)]
    rows_a = (a / "descriptions.csv").read_bytes().split(b"\r")[1:]
    rows_b = (b / "descriptions.csv").read_bytes().split(b"\r")[1:]
    per = len(rows_b) - 1
    total += 1
    same += rows_a[:per] == rows_b[:per]
    return same, total


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    ap.add_argument("--scenes", type=int, default=1000)
    ap.add_argument("--eval-scenes", type=int, default=200)
    args = ap.parse_args()
    g = replace(generator_settings(OmegaConf.load(ROOT / "conf" / "data" / "synthetic.yaml")), scenes=args.scenes)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        big = generate_corpus(g, Path(tmp) / "big", workers=2, progress=False)
        seconds = time.perf_counter() - t0
        small = generate_corpus(replace(g, scenes=50), Path(tmp) / "small", workers=1, progress=False)
        same, total = _same_files(big, small, 50)
        corpus = _subset(load_corpus(big), args.eval_scenes)
        t1 = time.perf_counter()
        rep = perception_report(corpus, Perceiver(cache_dir=None)).as_report()["segmentation"]
        rgbd_seconds = (time.perf_counter() - t1) / len(corpus.scenes)
        matched = found = objects = 0
        t2 = time.perf_counter()
        for scene in corpus.scenes.values():
            segs = segment_rgb(read_image(scene.clean_image))
            matched += len(match_boxes([o.bbox for o in scene.objects], [s.box for s in segs], 0.5))
            found += len(segs)
            objects += len(scene.objects)
        rgb_seconds = (time.perf_counter() - t2) / len(corpus.scenes)
    report = {
        "scenes": args.scenes,
        "seconds": seconds,
        "seconds_per_1000_scenes": seconds * 1000 / args.scenes,
        "ratio_to_target_60s": seconds * 1000 / args.scenes / TARGET_SECONDS,
        "byte_identical_files": f"{same}/{total}",
        "deterministic": same == total,
        "segmentation": {"object_recall": rep["object_recall"], "object_precision": rep["object_precision"],
                         "scenes": len(corpus.scenes), "objects": rep["objects"],
                         "seconds_per_scene": rgbd_seconds},  # fmt: skip
        "segmentation_rgb_baseline": {"object_recall": matched / max(objects, 1),
                                      "object_precision": matched / max(found, 1),
                                      "seconds_per_scene": rgb_seconds},  # fmt: skip
        "pointing_accuracy": rep["pointing_accuracy"],
        "no_dwell_silent": rep["no_dwell_silent"],
        "tracks": rep["tracks"],
    }
    print(json.dumps(report, indent=2))
    if args.out:
        atomic_write_json(args.out, report)


if __name__ == "__main__":
    main()
