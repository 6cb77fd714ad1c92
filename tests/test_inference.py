"""LP vs MILP vs brute-force enumeration of knowledge bases, on small random problems (infeasible ones too)."""

import itertools
import zlib

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from lsp_torch.inference import build_structure, make_solver
from lsp_torch.inference.ilp import ProblemKind
from lsp_torch.inference.solve import box_bound
from lsp_torch.semantics.graph import BoolKB, compile_graph, evaluate_choices
from lsp_torch.semantics.notation import from_string

STATEMENTS = [
    "λx.∃y.orange(x) ∧ mug(x) ∧ on-rel(x,y) ∧ the{y|table(y)}",
    "λx.the{x|ball(x)}",
    "λx.∃y.ball(x) ∧ on-rel(x,y) ∧ the{y|cube(y)}",
    "λx.a{x|mug(x)}",
    "λx.∃y.mug(x) ∧ on-rel(x,y) ∧ left-rel(x,y) ∧ a{y|cube(y)}",
    "λx.∃y.∃z.ball(x) ∧ on-rel(x,y) ∧ cube(y) ∧ on-rel(y,z) ∧ the{z|ball(z)}",
]


def brute_force(graph, E, cats, rels, cs, rs, kind, gold, reading):  # type: ignore[no-untyped-def]
    """The ILP optimum by enumerating every knowledge base over the mentioned predicates."""
    pairs = [(a, b) for a in range(E) for b in range(E) if a != b]
    nc, nr = len(cats) * E, len(rels) * len(pairs)
    best = -np.inf
    for bits in itertools.product([0, 1], repeat=nc + nr):
        kb = BoolKB(E)
        score = 0.0
        for i, c in enumerate(cats):
            v = bits[i * E : (i + 1) * E]
            kb.categories[c] = torch.tensor(v, dtype=torch.bool)
            score += float(np.dot(cs[i], v))
        for j, r in enumerate(rels):
            m = torch.zeros(E, E, dtype=torch.bool)
            for k, (a, b) in enumerate(pairs):
                if bits[nc + j * len(pairs) + k]:
                    m[a, b] = True
                    score += rs[j][a][b]
            kb.relations[r] = m
        for ev in evaluate_choices(graph, kb, reading):
            if not ev.presuppositions_hold:
                continue
            den = ev.denotation.numpy()
            if kind == "gold" and not (den == gold).all():
                continue
            best = max(best, score + (float((den != gold).sum()) if kind == "loss" else 0.0))
    return best


@pytest.mark.parametrize("text", STATEMENTS)
@pytest.mark.parametrize("reading", ["literal", "relational"])
def test_lp_milp_and_enumeration_agree(text, reading):
    rng = np.random.default_rng(zlib.crc32(f"{text}|{reading}".encode()))  # the same draws in every process
    graph = compile_graph(from_string(text))
    E = 2 if len(graph.relations) > 1 or len(graph.categories) > 2 else 3
    solvers = {name: make_solver(name) for name in ("lp", "highs", "milp", "cvxpy")}
    for kind in ProblemKind:
        s, cats, rels = build_structure(graph, E, kind, reading)
        for _ in range(3):
            cs, rs = rng.normal(size=(len(cats), E)), rng.normal(size=(len(rels), E, E))
            gold = np.zeros(E, dtype=bool)
            gold[rng.integers(E)] = True
            if rng.random() < 0.3:
                gold[:] = True  # often infeasible under "the": every segment cannot be the one referent
            expected = brute_force(graph, E, cats, rels, cs, rs, kind.value, gold, reading)
            for name, solver in solvers.items():
                sol = solver.solve(s, cs, rs, gold)
                if np.isinf(expected):
                    assert not sol.feasible, (name, kind)
                else:
                    assert sol.feasible and sol.objective == pytest.approx(expected, abs=1e-5), (name, kind)


def test_gold_constrained_root_is_gold_and_loss_augmented_dominates():
    rng = np.random.default_rng(0)
    graph = compile_graph(from_string(STATEMENTS[0]))
    gold = np.array([True, False, False])
    g, cats, rels = build_structure(graph, 3, "gold")
    loss, _, _ = build_structure(graph, 3, "loss")
    solver = make_solver("lp")
    for _ in range(20):
        cs, rs = rng.normal(size=(len(cats), 3)), rng.normal(size=(len(rels), 3, 3))
        sg, sl = solver.solve(g, cs, rs, gold), solver.solve(loss, cs, rs, gold)
        assert (sg.root(g) == gold).all()
        assert sl.objective >= sg.objective - 1e-9


def test_structures_are_shared_by_shape_not_predicate_names():
    a = build_structure(compile_graph(from_string("λx.∃y.red(x) ∧ on-rel(x,y) ∧ cube(y)")), 3, "gold")
    b = build_structure(compile_graph(from_string("λx.∃y.blue(x) ∧ left-rel(x,y) ∧ ball(y)")), 3, "gold")
    assert a[0].key == b[0].key and a[1] != b[1]


def test_infeasible_presupposition_reported_not_raised():
    graph = compile_graph(from_string("λx.the{x|ball(x)}"))
    s, cats, _ = build_structure(graph, 3, "gold")
    sol = make_solver("lp").solve(s, np.zeros((1, 3)), np.zeros((0, 3, 3)), np.array([True, True, False]))
    assert not sol.feasible and sol.objective == float("-inf")


def test_bad_gold_shape_is_named():
    graph = compile_graph(from_string("λx.ball(x)"))
    s, _, _ = build_structure(graph, 3, "gold")
    with pytest.raises(ValueError, match="shape"):
        make_solver("lp").solve(s, np.zeros((1, 3)), np.zeros((0, 3, 3)), np.array([True]))


@pytest.mark.parametrize("reading", ["literal", "relational"])
@pytest.mark.parametrize("search_work, mip_nodes", [(None, None), (0, None), (0, 0)])
def test_branch_and_bound_matches_the_mip_solver_on_fractional_relaxations(reading, search_work, mip_nodes,
                                                                           monkeypatch):  # fmt: skip
    """The exact fallback of the LP path, on the problems where it is needed: those whose LP optimum is not
    integral (found by solving the relaxation with HiGHS and keeping the fractional ones); with no work for the
    depth-first search, HiGHS's MIP solver without presolve must answer the same, and with no nodes for that
    either, its second try with presolve."""
    from lsp_torch.inference import solve
    from lsp_torch.inference.solve import _branch_and_bound, _milp_scipy

    if search_work is not None:
        monkeypatch.setattr(solve, "BNB_MAX_WORK", search_work)
    if mip_nodes is not None:
        monkeypatch.setattr(solve, "MIP_MAX_NODES", mip_nodes)
        second_tries = []
        monkeypatch.setattr(solve, "_milp_scipy", lambda *a: second_tries.append(1) or _milp_scipy(*a))
    rng = np.random.default_rng(7)
    highs = make_solver("highs")
    fractional = 0
    for text in STATEMENTS:
        graph = compile_graph(from_string(text))
        for kind in ProblemKind:
            s, cats, rels = build_structure(graph, 4, kind, reading)
            for _ in range(15):
                cs, rs = rng.normal(size=(len(cats), 4)), rng.normal(size=(len(rels), 4, 4))
                gold = np.zeros(4, dtype=bool)
                gold[rng.integers(4)] = True
                c, b = s.objective(cs, rs, gold), s.rhs_eq(gold)
                lp = highs._lp(s, c, b)
                if lp is None or np.abs(lp - np.round(lp)).max() < 1e-6:
                    continue
                fractional += 1
                exact, reference = _branch_and_bound(s, c, b), _milp_scipy(s, c, b)
                assert (exact is None) == (reference is None)
                if exact is not None:
                    assert c @ exact == pytest.approx(c @ reference, abs=1e-6)
                    assert np.all((exact == 0) | (exact == 1))
    assert fractional >= 3, "no fractional relaxations were drawn: the test would prove nothing"
    if mip_nodes is not None:
        assert len(second_tries) >= fractional, "the second try was never taken"


@settings(max_examples=30, deadline=None, derandomize=True)
@given(text=st.sampled_from(STATEMENTS), reading=st.sampled_from(["literal", "relational"]),
       kind=st.sampled_from(list(ProblemKind)), scores=st.lists(st.integers(-20, 20), min_size=64, max_size=64),
       target=st.integers(0, 2))  # fmt: skip
def test_property_lp_path_reaches_the_enumerated_optimum(text, reading, kind, scores, target):
    """The default LP path (relaxation, integrality check, exact fallback) against enumerating every knowledge
    base, on scores hypothesis draws (in tenths: ties and fractional relaxations both occur)."""
    graph = compile_graph(from_string(text))
    E = 2 if len(graph.relations) > 1 or len(graph.categories) > 2 else 3
    s, cats, rels = build_structure(graph, E, kind, reading)
    flat = np.asarray(scores, dtype=float) / 10
    cs = flat[: len(cats) * E].reshape(len(cats), E)
    rs = np.resize(flat[::-1], len(rels) * E * E).reshape(len(rels), E, E)
    gold = np.zeros(E, dtype=bool)
    gold[target % E] = True
    expected = brute_force(graph, E, cats, rels, cs, rs, kind.value, gold, reading)
    sol = make_solver("lp").solve(s, cs, rs, gold)
    if np.isinf(expected):
        assert not sol.feasible
    else:
        assert sol.feasible and sol.objective == pytest.approx(expected, abs=1e-5)


@pytest.mark.parametrize("reading", ["literal", "relational", "soft"])
def test_posed_bound_is_above_the_lp_bound_which_is_above_the_optimum(reading):
    """The bound of a posed problem (no solve) may leave a candidate's LP unsolved only if it is a real bound;
    a determiner's one referent must tighten it below the plain box bound somewhere (the loss of one wrong
    referent, not of every segment), or it would prune nothing that the loss-augmented problems pose."""
    rng = np.random.default_rng(7)
    solver, tighter = make_solver("lp"), 0
    for text in STATEMENTS:
        graph = compile_graph(from_string(text))
        for kind in ProblemKind:
            s, cats, rels = build_structure(graph, 5, kind, reading)
            for _ in range(5):
                cs, rs = rng.normal(size=(len(cats), 5)), rng.normal(size=(len(rels), 5, 5))
                gold = np.eye(5, dtype=bool)[rng.integers(5)]
                posed = solver.pose(s, cs, rs, gold)
                relaxed = solver.solve_relaxation(s, posed)
                exact = solver.complete(s, relaxed)
                assert not posed.solved and relaxed.solved
                assert posed.bound >= relaxed.bound - 1e-7 and relaxed.bound >= exact.objective - 1e-7, (text, kind)
                plain = box_bound(s, posed.c, posed.b_eq, posed.const, rows=[])
                assert plain >= posed.bound - 1e-9
                tighter += int(kind is ProblemKind.LOSS and plain > posed.bound + 1.0)
    assert tighter > 0
