"""Peak memory of training on large scenes: the model's bounded cache of compiled LP structures against none.

    python benchmarks/memory.py --out F [--E 15] [--N 300] [--epochs 2]

Each setting trains in a process of its own (peak resident memory is a process's): fold 0 of a synthetic corpus
with E objects asked a scene and about N descriptions (``benchmarks/scaling.py``'s corpus), ``--epochs`` epochs
and the fold's held-out evaluation, once with ``STRUCTURE_VARS_MAX`` as shipped and once unbounded (the
baseline: every structure kept, as before session 12). Prints and writes both runs' peak RSS, time, structures
kept and the ratios; the two must train alike (same hinge and held-out accuracy), since dropping a structure
only costs its recompilation.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from lsp_torch.config import PROJECT_ROOT  # noqa: E402
from lsp_torch.io import atomic_write_json  # noqa: E402


def child(E: int, N: int, epochs: int, budget: float) -> dict:
    """One training run in this process with the structure budget ``budget`` (inf: unbounded)."""
    import time

    import torch
    from scaling import train_cfg

    from lsp_torch.experiment import prepare, train
    from lsp_torch.learning import model as model_module
    from lsp_torch.learning.trainer import peak_rss_mb

    model_module.STRUCTURE_VARS_MAX = budget
    kept: list = []
    build = model_module.LSPModel.structure

    def structure(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        if not kept or kept[-1] is not self:
            kept.append(self)
        return build(self, *args, **kwargs)

    model_module.LSPModel.structure = structure  # type: ignore[method-assign]
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        cfg = train_cfg(E, N, run, PROJECT_ROOT / ".cache")
        cfg.trainer.epochs = epochs
        prepare(cfg)  # generates and perceives the corpus once, outside the timing
        before = peak_rss_mb()
        t0 = time.perf_counter()
        metrics = train(cfg, run)
        seconds = time.perf_counter() - t0
        history = torch.load(run / "fold0" / "checkpoint.pt", weights_only=False)["history"]
    return {"budget_vars": None if math.isinf(budget) else budget, "peak_rss_mb": peak_rss_mb(),
            "peak_rss_mb_before_training": before, "seconds": seconds,
            "structures_kept": sum(len(m._structures) for m in kept),
            "structure_vars_kept": sum(m._structure_vars for m in kept),
            "hinge": [h["hinge"] for h in history], "heldout_accuracy": metrics["accuracy"]}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    ap.add_argument("--E", type=int, default=15)
    ap.add_argument("--N", type=int, default=300)
    ap.add_argument("--epochs", type=int, default=2)
    ap.add_argument("--child", type=float, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        print(json.dumps(child(args.E, args.N, args.epochs, args.child)))
        return
    from lsp_torch.learning.model import STRUCTURE_VARS_MAX

    report: dict = {"E": args.E, "N": args.N, "epochs": args.epochs}
    for name, budget in (("bounded", float(STRUCTURE_VARS_MAX)), ("unbounded", math.inf)):
        cmd = [sys.executable, __file__, "--E", str(args.E), "--N", str(args.N), "--epochs", str(args.epochs),
               "--child", str(budget)]  # fmt: skip
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        report[name] = r = json.loads(out.strip().splitlines()[-1])
        print(f"{name:>9}: peak {r['peak_rss_mb']:7.0f} MB (before training {r['peak_rss_mb_before_training']:.0f}),"
              f" {r['seconds']:6.1f} s, {r['structures_kept']} structures kept ({r['structure_vars_kept']} variables),"
              f" hinge {r['hinge']}, held-out {r['heldout_accuracy']:.3f}", flush=True)  # fmt: skip
    b, u = report["bounded"], report["unbounded"]
    report["peak_rss_ratio"] = b["peak_rss_mb"] / u["peak_rss_mb"]
    report["time_ratio"] = b["seconds"] / u["seconds"]
    report["same_training"] = b["hinge"] == u["hinge"] and b["heldout_accuracy"] == u["heldout_accuracy"]
    print(f"bounded / unbounded: peak RSS {report['peak_rss_ratio']:.2f}x, time {report['time_ratio']:.2f}x, "
          f"same training: {report['same_training']}")
    if args.out:
        atomic_write_json(args.out, report)


if __name__ == "__main__":
    main()
