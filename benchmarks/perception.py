"""RGB segmentation time per picture (issue 14: <= 0.2 s at 640x480), against an older revision in the same run.

    python benchmarks/perception.py --out outputs/bench_perception.json [--baseline REV] [--pictures 20]
        [--corpus DIR ...]

Segments the first ``--pictures`` clean pictures of each corpus folder (default: GRE3D3 and Stars2 under
``../shared/data``) with ``segment_rgb`` and its default settings, and reports seconds per picture, the same
scaled to 640x480 by pixel count, and the ratio to the 0.2 s target. ``--baseline REV`` loads REV's
``lsp_torch/perception/segmentation.py`` (the rest of the package is this checkout's), times it on the same
pictures in the same run, and counts the pictures whose segments are identical.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from lsp_torch.data.corpus import load_corpus  # noqa: E402
from lsp_torch.io import atomic_write_json  # noqa: E402
from lsp_torch.perception import segmentation  # noqa: E402
from lsp_torch.perception.scene import read_image  # noqa: E402

TARGET_SECONDS = 0.2
TARGET_PIXELS = 640 * 480


def _module_at(rev: str, folder: Path) -> ModuleType:
    """REV's segmentation module, imported under another name."""
    source = subprocess.run(["git", "show", f"{rev}:lsp_torch/perception/segmentation.py"], cwd=ROOT, check=True,
                            capture_output=True, text=True).stdout  # fmt: skip
    path = folder / "segmentation_baseline.py"
    path.write_text(source, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("segmentation_baseline", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _time(module: ModuleType, images: list[np.ndarray]) -> tuple[float, list]:
    params = module.SegmentationParams()
    module.segment_rgb(images[0], params)  # warm up
    start, out = time.perf_counter(), []
    for image in images:
        out.append(module.segment_rgb(image, params))
    return (time.perf_counter() - start) / len(images), out


def _same(a: list, b: list) -> bool:
    if len(a) != len(b):
        return False
    return all(x.box == y.box and np.array_equal(x.mask, y.mask) for x, y in zip(a, b, strict=True))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--baseline", default=None, help="a git revision whose segmenter to time in the same run")
    ap.add_argument("--pictures", type=int, default=20)
    ap.add_argument("--corpus", type=Path, nargs="*",
                    default=[ROOT.parent / "shared" / "data" / "gre3d3", ROOT.parent / "shared" / "data" / "stars2"])
    args = ap.parse_args()
    report: dict = {"target_seconds_at_640x480": TARGET_SECONDS, "corpora": {}}
    with tempfile.TemporaryDirectory() as tmp:
        baseline = _module_at(args.baseline, Path(tmp)) if args.baseline else None
        for root in args.corpus:
            corpus = load_corpus(root)
            scenes = list(corpus.scenes.values())[: args.pictures]
            images = [read_image(s.clean_image) for s in scenes]
            pixels = float(np.mean([im.shape[0] * im.shape[1] for im in images]))
            seconds, segs = _time(segmentation, images)
            row = {"pictures": len(images), "size": f"{images[0].shape[1]}x{images[0].shape[0]}",
                   "seconds_per_picture": seconds, "seconds_at_640x480": seconds * TARGET_PIXELS / pixels}  # fmt: skip
            row["ratio_to_target"] = row["seconds_at_640x480"] / TARGET_SECONDS
            line = (f"{root.name}: {row['size']}, {seconds:.3f} s a picture, {row['seconds_at_640x480']:.3f} s at "
                    f"640x480 ({row['ratio_to_target']:.2f}x the target)")  # fmt: skip
            if baseline is not None:
                base_seconds, base_segs = _time(baseline, images)
                row["baseline_seconds_per_picture"] = base_seconds
                row["ratio_to_baseline"] = seconds / base_seconds
                row["identical_pictures"] = sum(_same(a, b) for a, b in zip(segs, base_segs, strict=True))
                line += (f"; {args.baseline}: {base_seconds:.3f} s, ratio {row['ratio_to_baseline']:.2f}, identical "
                         f"segments on {row['identical_pictures']} of {len(images)}")  # fmt: skip
            print(line)
            report["corpora"][root.name] = row
    if args.baseline:
        report["baseline"] = args.baseline
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out, report)
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
