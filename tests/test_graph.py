import pytest
import torch

from lsp_torch.semantics.graph import BoolKB, CompileError, compile_graph, evaluate, evaluate_choices
from lsp_torch.semantics.notation import from_string


def _set(n, *idx):
    return torch.tensor([i in idx for i in range(n)])


def _rel(n, *pairs):
    m = torch.zeros(n, n, dtype=torch.bool)
    for a, b in pairs:
        m[a, b] = True
    return m


@pytest.fixture
def fig2a() -> BoolKB:
    """Γ = {mug(1), mug(3), orange(1), table(2), on-rel(1,2), on-rel(3,2), left-rel(3,1)}; segment k is index k-1."""
    return BoolKB(
        3,
        {"mug": _set(3, 0, 2), "orange": _set(3, 0), "table": _set(3, 1)},
        {"on-rel": _rel(3, (0, 1), (2, 1)), "left-rel": _rel(3, (2, 0))},
    )


def test_figure_2_denotation_and_grounding(fig2a):
    graph = compile_graph(from_string("λx.∃y.orange(x) ∧ mug(x) ∧ on-rel(x,y) ∧ table(y)"))
    ev = evaluate(graph, fig2a)
    assert ev.denotation.tolist() == [True, False, False]  # {1}
    assert graph.variables() == ("x", "y")
    assert ev.tuples() == {(0, 1)}  # grounding {(1, 2)}
    g = ev.grounding()
    assert g["x"].tolist() == [True, False, False] and g["y"].tolist() == [False, True, False]
    assert graph.categories == ("mug", "orange", "table") and graph.relations == ("on-rel",)


def test_mug_on_the_table_denotes_both_mugs(fig2a):
    ev = evaluate(compile_graph(from_string("λx.∃y.mug(x) ∧ on-rel(x,y) ∧ table(y)")), fig2a)
    assert ev.denotation.tolist() == [True, False, True]
    assert ev.tuples() == {(0, 1), (2, 1)}


def test_the_presupposition_literal(fig2a):
    ok = evaluate(compile_graph(from_string("λx.∃y.mug(x) ∧ on-rel(x,y) ∧ the{y|table(y)}")), fig2a)
    assert ok.presuppositions_hold
    bad = evaluate(compile_graph(from_string("λx.the{x|mug(x)}")), fig2a)  # two mugs
    assert not bad.presuppositions_hold
    assert bad.checks[0].size == 2


def test_relational_reading_counts_landmarks_per_referent():
    # two cubes (1, 2); the ball (0) is on cube 1 only
    kb = BoolKB(3, {"ball": _set(3, 0), "cube": _set(3, 1, 2)}, {"on-rel": _rel(3, (0, 1))})
    graph = compile_graph(from_string("λx.∃y.ball(x) ∧ on-rel(x,y) ∧ the{y|cube(y)}"))
    assert not evaluate(graph, kb, "literal").presuppositions_hold
    rel = evaluate(graph, kb, "relational")
    assert rel.presuppositions_hold and rel.denotation.tolist() == [True, False, False]


def test_a_picks_one_element(fig2a):
    graph = compile_graph(from_string("λx.a{x|mug(x)}"))
    denotations = {tuple(ev.denotation.tolist()) for ev in evaluate_choices(graph, fig2a)}
    assert denotations == {(True, False, False), (False, False, True)}


def test_nested_relations_compile_to_a_tree():
    graph = compile_graph(from_string("λx.∃y.∃z.ball(x) ∧ on-rel(x,y) ∧ the{y|cube(y) ∧ left-rel(y,z) ∧ cube(z)}"))
    ops = [n.op for n in graph.nodes]
    assert ops.count("exists") == 2 and graph.marked


def test_not_tree_shaped_is_rejected():
    with pytest.raises(CompileError):
        compile_graph(from_string("λx.∃y.∃z.r(x,y) ∧ r(x,z) ∧ s(y,z)"))
    with pytest.raises(CompileError):
        compile_graph(from_string("λf.f"))
