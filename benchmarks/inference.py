"""Inference speed on problems from real GRE3D3 parses, side by side in one run.

Times per problem: a new cvxpy problem per solve (``naive``), cvxpy's DPP re-solve (``cvxpy``), the project's
path (``lp``: cvxpy-compiled matrices re-solved by Clarabel), the exact MILP (``milp``), and the floor, highspy
on the compiled matrices (``highs``). Also the LP's integrality rate and how often the default path reaches the
MILP optimum.

    python benchmarks/inference.py --out outputs/bench_inference.json [--problems 300]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from lsp_torch.config import PROJECT_ROOT  # noqa: E402
from lsp_torch.data import load_corpus  # noqa: E402
from lsp_torch.inference import build_structure, make_solver  # noqa: E402
from lsp_torch.inference.ilp import ProblemKind  # noqa: E402
from lsp_torch.io import atomic_write_json  # noqa: E402
from lsp_torch.semantics.chart import ChartParser  # noqa: E402
from lsp_torch.semantics.graph import CompileError, compile_graph  # noqa: E402
from lsp_torch.semantics.lexicon import induce_lexicon  # noqa: E402
from lsp_torch.semantics.tokens import tokenize_many  # noqa: E402


def problems(root: Path, n: int, seed: int, entities: int | None = None) -> list[tuple]:
    """(structure, category scores, relation scores, gold) from parses of real descriptions, random scores; with
    ``entities``, the same parses posed on scenes of that many objects (the gold one drawn at random)."""
    corpus = load_corpus(root)
    rng = np.random.default_rng(seed)
    lex = induce_lexicon([e.text for e in corpus.examples], "lsp_det")
    parser = ChartParser(lex)
    order = rng.permutation(len(corpus.examples))
    out = []
    toks = tokenize_many([corpus.examples[i].text for i in order])
    for i, t in zip(order, toks, strict=True):
        ex = corpus.examples[i]
        E = entities or len(corpus.scenes[ex.scene_id].objects)
        for p in parser.parse(t, {"skip": -1.0}, k=3):
            try:
                g = compile_graph(p.term)
            except CompileError:
                continue
            kind = [ProblemKind.GOLD, ProblemKind.LOSS, ProblemKind.PREDICT][len(out) % 3]
            reading = ["literal", "relational"][len(out) % 2]
            s, cats, rels = build_structure(g, E, kind, reading, one_object=kind is ProblemKind.PREDICT)
            gold = np.zeros(E, dtype=bool)
            gold[corpus.scenes[ex.scene_id].object_index(ex.target) if entities is None else rng.integers(E)] = True
            out.append((s, rng.normal(size=(len(cats), E)), rng.normal(size=(len(rels), E, E)), gold))
            if len(out) >= n:
                return out
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(PROJECT_ROOT.parent / "shared" / "data" / "gre3d3"))
    ap.add_argument("--problems", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3, help="re-solves per problem with new scores (after the first)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    probs = problems(Path(args.data), args.problems, args.seed)
    rng = np.random.default_rng(args.seed + 1)
    names = ["naive", "cvxpy", "lp", "highs", "milp"]
    solvers = {n: make_solver(n) for n in names}
    times: dict[str, list[float]] = {n: [] for n in names}
    integral = matches = total = 0
    for s, cs, rs, gold in probs:
        for n in names:  # warm-up: compile each structure once, as training does
            solvers[n].solve(s, cs, rs, gold)
        for _ in range(args.repeats):
            cs2 = cs + rng.normal(size=cs.shape)
            rs2 = rs + rng.normal(size=rs.shape)
            sols = {}
            for n in names:
                t0 = time.perf_counter()
                sols[n] = solvers[n].solve(s, cs2, rs2, gold)
                times[n].append(time.perf_counter() - t0)
            total += 1
            integral += int(sols["lp"].integral)
            a, b = sols["lp"].objective, sols["milp"].objective
            matches += int((np.isinf(a) and np.isinf(b)) or abs(a - b) <= 1e-6 * max(1.0, abs(b)))
    ms = {n: 1000 * statistics.mean(v) for n, v in times.items()}
    med = {n: 1000 * statistics.median(v) for n, v in times.items()}
    report = {
        "speedup_vs_naive": ms["naive"] / ms["lp"],
        "ratio_to_floor": ms["lp"] / ms["highs"],
        "speedup_vs_naive_median": med["naive"] / med["lp"],
        "ratio_to_floor_median": med["lp"] / med["highs"],
        "lp_matches_milp": matches / max(total, 1),
        "integral_rate": integral / max(total, 1),
        "ms_per_problem": ms,
        "median_ms_per_problem": med,
        "problems": len(probs),
        "solves_per_solver": total,
        "entities": sorted({s.num_entities for s, *_ in probs}),
    }
    print(f"{len(probs)} structures from GRE3D3 parses, {total} timed solves per solver")
    for n in names:
        print(f"  {n:<6} mean {ms[n]:7.3f} ms   median {med[n]:7.3f} ms")
    print(f"  default path (lp) vs naive: {report['speedup_vs_naive']:.1f}x faster in the mean, "
          f"{report['speedup_vs_naive_median']:.1f}x in the median; vs highspy floor: {report['ratio_to_floor']:.2f}x "
          f"(median {report['ratio_to_floor_median']:.2f}x)")  # fmt: skip
    print(f"  LP integral: {report['integral_rate']:.3f}; reaches the MILP optimum: {report['lp_matches_milp']:.3f}")
    if args.out:
        atomic_write_json(args.out, report)


if __name__ == "__main__":
    main()
