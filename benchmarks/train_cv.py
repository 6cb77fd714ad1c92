"""Wall-clock time of the full cross-validation, ``python train.py data=gre3d3`` (all folds of LSP+det).

    python benchmarks/train_cv.py --out outputs/bench_train_cv.json [-- extra overrides]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    ap.add_argument("overrides", nargs="*", help="extra Hydra overrides, e.g. model=lsp")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "train.py", "data=gre3d3", f"run_dir={tmp}/run", "trainer.progress=false",
               *args.overrides]  # fmt: skip
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        seconds = time.perf_counter() - t0
        metrics = json.loads((Path(tmp) / "run" / "metrics.json").read_text())
    report = {"seconds": seconds, "accuracy": metrics["accuracy"], "command": " ".join(cmd[1:])}
    print(f"python train.py data=gre3d3 {' '.join(args.overrides)}: {seconds:.1f} s, held-out accuracy "
          f"{metrics['accuracy']:.3f}")  # fmt: skip
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
