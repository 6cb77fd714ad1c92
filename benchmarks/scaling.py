"""How inference and training cost grow with objects per scene (E) and corpus size (N), on synthetic data.

(a) Per-solve time of the default inference path (``lp``: Clarabel on the structure's conic form) beside a new
    cvxpy problem per solve (``naive``) and highspy (``highs``), on the evaluation graphs of real GRE3D3 parses
    posed on scenes of E objects, E in ``--solve-E``.
(b) Training time of one epoch (fold 0, LSP+det, RGB-D segments, no per-epoch evaluation) per 1000 training
    descriptions, on synthetic corpora of E objects a scene and N descriptions, over ``--train-E`` x
    ``--train-N``; with a profile of one of the runs (chart parsing, classifier scores, LP building, solving,
    the rest), and the log-log slopes ``slope_N`` (epoch time against N at the smallest E) and ``slope_E``
    (per-solve time against E).

    python benchmarks/scaling.py --out outputs/bench_scaling.json [--plot docs/images/scaling.png]
        [--solve-E 3 5 7 10 15 20] [--train-E 3 7 15] [--train-N 300 600 1200 2400]
    python benchmarks/scaling.py --replot a.json b.json --plot docs/images/scaling.png

The report is rewritten after every measurement, so a run that is stopped keeps what it measured.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from hydra import compose, initialize_config_dir  # noqa: E402
from inference import problems  # noqa: E402

from lsp_torch.config import PROJECT_ROOT  # noqa: E402
from lsp_torch.experiment import prepare, train  # noqa: E402
from lsp_torch.inference import make_solver  # noqa: E402
from lsp_torch.io import atomic_write_json  # noqa: E402

SOLVERS = ("lp", "naive", "highs")
#: Where a training epoch's time goes: profile entries (file suffix, function) summed into named parts.
PARTS = {
    "chart parsing": [("semantics/chart.py", "parse")],
    "classifier scores and backward": [("learning/model.py", "scene_scores"), ("torch/_tensor.py", "backward")],
    "LP building": [("inference/ilp.py", "build_structure"), ("inference/solve.py", "pose")],
    "solving": [("inference/solve.py", "solve_relaxation"), ("inference/solve.py", "complete"),
                ("inference/solve.py", "canonical")],
}


def per_solve(entities: list[int], n_problems: int, seed: int,
              done: Callable[[int, dict[str, float]], None] | None = None) -> dict[int, dict[str, float]]:  # fmt: skip
    """Median ms per solve for each back end at each E (each structure compiled once before timing), with the
    mean and 90th percentile (the fallbacks of fractional relaxations live in the tail) and the share of
    relaxations that were integral; ``done`` gets each E's figures as they come."""
    data = PROJECT_ROOT.parent / "shared" / "data" / "gre3d3"
    out: dict[int, dict[str, float]] = {}
    for E in entities:
        probs = problems(data, n_problems, seed, entities=E)
        solvers = {n: make_solver(n) for n in SOLVERS}
        rng = np.random.default_rng(seed + E)
        times: dict[str, list[float]] = {n: [] for n in SOLVERS}
        integral = []
        for s, cs, rs, gold in probs:
            for n in SOLVERS:
                solvers[n].solve(s, cs, rs, gold)
            cs2, rs2 = cs + rng.normal(size=cs.shape), rs + rng.normal(size=rs.shape)
            for n in SOLVERS:
                t0 = time.perf_counter()
                sol = solvers[n].solve(s, cs2, rs2, gold)
                times[n].append(time.perf_counter() - t0)
                if n == "lp":
                    integral.append(sol.integral)
        out[E] = {n: 1000 * statistics.median(v) for n, v in times.items()}
        out[E] |= {f"{n}_mean": 1000 * statistics.fmean(v) for n, v in times.items()}
        out[E] |= {f"{n}_p90": 1000 * float(np.percentile(v, 90)) for n, v in times.items()}
        out[E]["lp_integral"] = float(np.mean(integral))
        out[E]["problems"] = len(probs)
        print(f"E={E:>2}: " + "  ".join(f"{n} {out[E][n]:7.2f} ms (mean {out[E][n + '_mean']:7.1f})" for n in SOLVERS)
              + f"  LP integral {out[E]['lp_integral']:.2f}", flush=True)  # fmt: skip
        if done is not None:
            done(E, out[E])
    return out


def train_cfg(E: int, N: int, run_dir: Path, cache: Path):  # type: ignore[no-untyped-def]
    overrides = [
        f"data.generator.scenes={max(N // 3, 10)}",
        "data.generator.descriptions_per_scene=3",
        f"data.generator.scene.min_objects={E}",
        f"data.generator.scene.max_objects={E}",
        "trainer.epochs=1",
        "trainer.eval_every=0",
        "trainer.progress=false",
        "fold_subset=[0]",
        "n_jobs=1",
        "logger=none",
        f"paths.cache_dir={cache}",
        f"run_dir={run_dir}",
    ]
    with initialize_config_dir(config_dir=str(PROJECT_ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=overrides)


def epoch_time(E: int, N: int, cache: Path, profile: Path | None = None) -> dict[str, float]:
    """One training epoch of fold 0 on a synthetic corpus of E objects a scene and about N descriptions."""
    with tempfile.TemporaryDirectory() as tmp:
        cfg = train_cfg(E, N, Path(tmp) / "run", cache)
        corpus, _, folds = prepare(cfg)  # generates and perceives the corpus once, outside the timing
        n_train = len(folds[0].train)
        prof = cProfile.Profile() if profile else None
        if prof:
            prof.enable()
        train(cfg, Path(tmp) / "run")
        if prof:
            prof.disable()
            prof.dump_stats(profile)
        history = torch.load(Path(tmp) / "run" / "fold0" / "checkpoint.pt", weights_only=False)["history"]
    h = history[-1]
    objects = float(np.mean([len(sc.objects) for sc in corpus.scenes.values()]))
    return {"E": E, "objects_mean": objects, "N": len(corpus.examples), "train_descriptions": n_train,
            "epoch_seconds": h["epoch_seconds"],
            "solve_seconds": h["solve_seconds"], "solves": h["solves"], "integral_rate": h["integral_rate"],
            "seconds_per_1000": 1000 * h["epoch_seconds"] / max(n_train, 1)}  # fmt: skip


def profile_parts(path: Path) -> dict[str, float]:
    """Seconds of the profiled run in each part of ``PARTS`` (cumulative times; the rest is Python overhead,
    gradient steps and bookkeeping)."""
    stats = pstats.Stats(str(path)).stats  # type: ignore[attr-defined]
    total = max(ct for (_, _, _), (_, _, _, ct, _) in stats.items())
    parts = {}
    for name, keys in PARTS.items():
        parts[name] = sum(ct for (f, _, fn), (_, _, _, ct, _) in stats.items()
                          if any(f.endswith(suffix) and fn == want for suffix, want in keys))  # fmt: skip
    parts["the rest"] = max(total - sum(parts.values()), 0.0)
    return parts


def slope(xs: list[float], ys: list[float]) -> float:
    """The least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0]) if len(xs) >= 2 else float("nan")


def plot(solve: dict[int, dict[str, float]], runs: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    Es = sorted(solve)
    for n in SOLVERS:
        a.loglog(Es, [solve[E][n] for E in Es], "o-", label=n)
    a.set_xticks(Es, [str(E) for E in Es], minor=False)
    a.minorticks_off()
    a.set_xlabel("objects per scene E")
    a.set_ylabel("median ms per solve")
    a.legend()
    a.set_title("(a) inference")
    for E in sorted({r["E"] for r in runs}):
        rs = sorted((r for r in runs if r["E"] == E), key=lambda r: r["N"])
        placed = np.mean([r["objects_mean"] for r in rs])
        b.loglog([r["N"] for r in rs], [r["epoch_seconds"] for r in rs], "o-", label=f"E={E} ({placed:.1f} placed)")
    Ns = sorted({r["N"] for r in runs})
    b.set_xticks(Ns, [str(N) for N in Ns], minor=False)
    b.minorticks_off()
    b.set_xlabel("descriptions N")
    b.set_ylabel("seconds per epoch (fold 0)")
    b.legend()
    b.set_title("(b) training")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None)
    ap.add_argument("--plot", default=None)
    ap.add_argument("--replot", nargs="*", default=None, metavar="JSON",
                    help="only draw --plot from reports written before (their per-solve and training figures)")
    ap.add_argument("--solve-E", type=int, nargs="*", default=[3, 5, 7, 10, 15, 20])
    ap.add_argument("--train-E", type=int, nargs="*", default=[3, 7, 15])
    ap.add_argument("--train-N", type=int, nargs="*", default=[300, 600, 1200, 2400])
    ap.add_argument("--problems", type=int, default=150)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.replot is not None:
        solve_r: dict[int, dict[str, float]] = {}
        runs_r: list[dict] = []
        for f in args.replot:
            old = json.loads(Path(f).read_text())
            solve_r |= {int(E): v for E, v in old.get("per_solve_median_ms", {}).items()}
            runs_r += old.get("training", [])
        plot(solve_r, runs_r, Path(args.plot or "scaling.png"))
        return
    report: dict = {"per_solve_median_ms": {}, "training": [], "profile": {}}

    def save() -> None:  # after every measurement: a long run that is stopped keeps what it measured
        if args.out:
            atomic_write_json(args.out, report)

    def solved(E: int, figures: dict[str, float]) -> None:
        report["per_solve_median_ms"][str(E)] = figures
        save()

    solve = per_solve(args.solve_E, args.problems, args.seed, solved) if args.solve_E else {}
    Es = sorted(solve)
    report["slope_E"] = slope(Es, [solve[E]["lp"] for E in Es]) if Es else float("nan")
    cache = PROJECT_ROOT / ".cache"
    runs = report["training"]
    prof = Path(tempfile.gettempdir()) / "lsp_scaling.prof"
    prof.unlink(missing_ok=True)
    smallest = min(args.train_E) if args.train_E else 0
    for E in args.train_E:
        for N in args.train_N:
            r = epoch_time(E, N, cache)
            runs.append(r)
            print(f"train E={E:>2} (mean {r['objects_mean']:.1f} objects) N={r['N']:>5}: {r['epoch_seconds']:7.1f} s "
                  f"an epoch, {r['seconds_per_1000']:6.1f} s per 1000 descriptions, LP integral "
                  f"{r['integral_rate']:.2f}", flush=True)  # fmt: skip
            by_n = sorted((r for r in runs if r["E"] == smallest), key=lambda r: r["N"])
            report["slope_N"] = slope([r["N"] for r in by_n], [r["epoch_seconds"] for r in by_n])
            save()
    if runs:  # the profile is its own run: cProfile slows what it watches
        middle = {"E": args.train_E[len(args.train_E) // 2], "N": args.train_N[len(args.train_N) // 2]}
        epoch_time(middle["E"], middle["N"], cache, prof)
        report["profile"], report["profiled_run"] = profile_parts(prof), middle
    print(f"slope_N {report.get('slope_N', float('nan')):.2f} (epoch time against N at E={smallest}); "
          f"slope_E {report['slope_E']:.2f} (lp per-solve time against E)")  # fmt: skip
    for name, sec in report["profile"].items():
        print(f"  {name:<32} {sec:7.1f} s")
    if args.plot:
        plot(solve, runs, Path(args.plot))
    save()


if __name__ == "__main__":
    main()
