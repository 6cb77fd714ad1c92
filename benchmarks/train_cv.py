"""Wall-clock time of the full cross-validation, ``python train.py data=gre3d3`` (all folds of LSP+det), and
the same command on an earlier commit in the same run, with the ratio.

    python benchmarks/train_cv.py --out outputs/bench_train_cv.json [--baseline REV] [-- extra overrides]

``--baseline REV`` checks REV out into a temporary git worktree and times it with this checkout's virtual
environment, corpus and perception cache; both runs see the same machine load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def timed_run(code: Path, run_dir: Path, overrides: list[str]) -> dict:
    """Run ``train.py data=gre3d3`` from ``code`` (paths pointed at this checkout's shared data and cache)."""
    cmd = [sys.executable, "train.py", "data=gre3d3", f"run_dir={run_dir}", "trainer.progress=false",
           f"paths.shared={ROOT.parent / 'shared'}", f"paths.cache_dir={ROOT / '.cache'}", *overrides]  # fmt: skip
    t0 = time.perf_counter()
    env = os.environ | {"PYTHONPATH": str(code)}  # that checkout's package, not the installed one
    subprocess.run(cmd, cwd=code, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seconds = time.perf_counter() - t0
    metrics = json.loads((run_dir / "metrics.json").read_text())
    return {"seconds": seconds, "accuracy": metrics["accuracy"], "per_fold": metrics["per_fold"],
            "command": " ".join(cmd[1:])}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    ap.add_argument("--baseline", default=None, help="a git revision to time in the same run (e.g. a tag)")
    ap.add_argument("overrides", nargs="*", help="extra Hydra overrides, e.g. model=lsp")
    args = ap.parse_args()
    report: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        if args.baseline:
            tree = Path(tmp) / "baseline"
            subprocess.run(["git", "worktree", "add", "--detach", str(tree), args.baseline], cwd=ROOT, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
            try:
                report["baseline"] = timed_run(tree, Path(tmp) / "base_run", args.overrides) | {"rev": args.baseline}
            finally:
                subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, check=False)
            print(f"baseline {args.baseline}: {report['baseline']['seconds']:.1f} s, held-out accuracy "
                  f"{report['baseline']['accuracy']:.3f}")  # fmt: skip
        report |= timed_run(ROOT, Path(tmp) / "run", args.overrides)
    print(f"python train.py data=gre3d3 {' '.join(args.overrides)}: {report['seconds']:.1f} s, held-out accuracy "
          f"{report['accuracy']:.3f}")  # fmt: skip
    if "baseline" in report:
        report["speedup"] = report["baseline"]["seconds"] / report["seconds"]
        print(f"speed-up over {args.baseline}: {report['speedup']:.2f}x")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
