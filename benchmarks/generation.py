"""Generation time per target with trained models, against the same search without the classifier prefilter.

Describes every segment of every held-out scene with the model of the fold that held it out (the Table III
setting), timing ``Generator.describe``; the baseline runs LSP on every candidate phrase for every segment.
Models come from ``--run-dir`` (a ``python train.py`` run; trained with the defaults when it has none).

    python benchmarks/generation.py --out outputs/bench_generation.json [--run-dir outputs/train/lsp_det]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hydra import compose, initialize_config_dir  # noqa: E402

from lsp_torch.config import PROJECT_ROOT  # noqa: E402
from lsp_torch.evaluation.generation import generation_settings  # noqa: E402
from lsp_torch.experiment import MODEL_FILE, train  # noqa: E402
from lsp_torch.generation.runs import RunGenerator  # noqa: E402
from lsp_torch.generation.search import Generator  # noqa: E402
from lsp_torch.io import atomic_write_json  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run-dir", default=str(PROJECT_ROOT / "outputs" / "train" / "lsp_det"))
    ap.add_argument("--out", default=None)
    ap.add_argument("--baseline-targets", type=int, default=12, help="targets timed for the slow baseline")
    args = ap.parse_args()
    run_dir = Path(args.run_dir)
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        if not list(run_dir.glob(f"fold*/{MODEL_FILE}")):
            print(f"no models in {run_dir}: training them (python train.py run_dir={run_dir})")
            train(compose("train", overrides=[f"run_dir={run_dir}", "trainer.progress=false"]), run_dir)
        settings = generation_settings(compose("generate", overrides=[f"run_dir={run_dir}"]))
    runs = RunGenerator(run_dir, settings)
    targets = [(sid, str(seg)) for sid, p in sorted(runs.perceived.items(), key=lambda kv: int(kv[0])
               if kv[0].isdigit() else 0) for seg in range(p.num_segments)]  # fmt: skip
    for sid, _ in targets[:1]:
        runs.describe_scene(sid, "0")  # load the fold's model and LM before timing
    times: dict[str, list[float]] = {"default": [], "no_prefilter": []}
    texts = []
    for i, (sid, seg) in enumerate(targets):
        fold = runs.fold(runs.fold_for_scene(sid))
        feats = runs.perceived[sid].features
        t0 = time.perf_counter()
        d = fold.generator.describe(feats, int(seg))
        times["default"].append(time.perf_counter() - t0)
        texts.append(d.text if d else "")
        if i < args.baseline_targets:
            g = fold.generator
            slow = Generator(g.model, g.lm, g.vocab, replace(settings, prefilter=False))
            t0 = time.perf_counter()
            slow.describe(feats, int(seg))
            times["no_prefilter"].append(time.perf_counter() - t0)
    med = {k: statistics.median(v) for k, v in times.items()}
    paired = statistics.median(times["default"][: len(times["no_prefilter"])])
    report = {
        "median_seconds_per_target": med["default"],
        "mean_seconds_per_target": statistics.mean(times["default"]),
        "max_seconds_per_target": max(times["default"]),
        "targets": len(times["default"]),
        "baseline_no_prefilter_median_seconds": med["no_prefilter"],
        "speedup_vs_no_prefilter": med["no_prefilter"] / paired if paired else None,
        "run_dir": str(run_dir),
        "examples": [{"scene": s, "segment": int(g), "text": t} for (s, g), t in zip(targets, texts, strict=True)][:10],
    }
    print(f"{report['targets']} targets: median {med['default']:.3f} s, "
          f"mean {report['mean_seconds_per_target']:.3f} s, "
          f"max {report['max_seconds_per_target']:.3f} s per description; without the prefilter median "
          f"{med['no_prefilter']:.3f} s (the prefilter's speedup on the same targets: "
          f"{report['speedup_vs_no_prefilter']:.2f}x)")  # fmt: skip
    if args.out:
        atomic_write_json(args.out, report)


if __name__ == "__main__":
    main()
