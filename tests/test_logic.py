import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lsp_torch.semantics.logic import (
    ET,
    And,
    App,
    E,
    Exists,
    Lam,
    Pred,
    Presup,
    TypeError_,
    Var,
    free_vars,
    normalize,
    simplify,
    type_of,
)  # fmt: skip
from lsp_torch.semantics.notation import NotationError, from_string, to_string


def test_beta_reduction_of_adjective_on_noun():
    orange = from_string("λf.λx.orange(x) ∧ f(x)")
    mug = from_string("λx.mug(x)")
    assert simplify(orange(mug)) == from_string("λx.orange(x) ∧ mug(x)")


def test_substitution_avoids_capture():
    # (λy.λx.r(x,y)) x  must not capture the free x
    t = simplify(App(Lam(Var("y"), Lam(Var("x"), Pred("r", 2)(Var("x"), Var("y")))), Var("x")))
    assert isinstance(t, Lam)
    assert t.var.name != "x"
    assert free_vars(t) == {"x"}
    assert t == from_string("λz.r(z,x)")


def test_alpha_equivalent_terms_are_equal_and_hash_equal():
    a, b = from_string("λx.∃y.on-rel(x,y)"), from_string("λu.∃v.on-rel(u,v)")
    assert a == b and hash(a) == hash(b)
    assert a != from_string("λx.∃y.on-rel(y,x)")


def test_existentials_are_pulled_out_of_conjunctions():
    t = simplify(from_string("λx.orange(x) ∧ (∃y.mug(x) ∧ on-rel(x,y) ∧ table(y))"))
    assert to_string(t) == "λx.∃y.orange(x) ∧ mug(x) ∧ on-rel(x,y) ∧ table(y)"


def test_types():
    on = from_string("λf.λg.λx.∃y.g(x) ∧ on-rel(x,y) ∧ f(y)")
    assert str(type_of(on)) == "<<e,t>,<<e,t>,<e,t>>>"
    with pytest.raises(TypeError_):
        type_of(App(Pred("mug"), Lam(Var("x"), Pred("mug")(Var("x")))))


def test_print_paper_notation():
    t = Lam(
        Var("x"),
        Exists(
            Var("y"),
            And(
                (
                    Pred("orange")(Var("x")),
                    Pred("on-rel", 2)(Var("x"), Var("y")),
                    Presup("the", Var("y"), Pred("table")(Var("y"))),
                )
            ),
        ),
    )
    assert to_string(t) == "λx.∃y.orange(x) ∧ on-rel(x,y) ∧ the{y|table(y)}"


@pytest.mark.parametrize(
    "text",
    [
        "λx.∃y.orange(x) ∧ mug(x) ∧ on-rel(x,y) ∧ table(y)",
        "λf.λx.the{x|f(x)}",
        "λr:<<e,t>,<e,t>>.r",
        "λf.λg.λx.∃y.g(x) ∧ on-rel(x,y) ∧ f(y)",
        "λx.∃y.(∃z.big(z) ∧ r-rel(y,z)) ∧ on-rel(x,y)",
        "λx.a{x|ball(x)}",
    ],
)
def test_print_read_round_trip(text):
    t = from_string(text)
    assert from_string(to_string(t)) == t
    assert to_string(t) == text


def test_ascii_notation_reads_the_same():
    assert from_string("\\x.exists y.mug(x) & on-rel(x,y)") == from_string("λx.∃y.mug(x) ∧ on-rel(x,y)")


def test_reader_errors_give_position():
    with pytest.raises(NotationError, match="at"):
        from_string("λx.mug(x) ∧ )")
    with pytest.raises(NotationError):
        from_string("λx.the{q|mug(q)}")  # presupposition on an unbound variable


# Random statements built from a small grammar round-trip through print and read.
_preds = st.sampled_from(["mug", "red", "table", "ball"])
_rels = st.sampled_from(["on-rel", "left-rel"])


@st.composite
def _formula(draw, var="x", depth=0):  # type: ignore[no-untyped-def]
    parts = [Pred(p)(Var(var)) for p in draw(st.lists(_preds, min_size=1, max_size=3))]
    if depth < 2 and draw(st.booleans()):
        child = f"y{depth}"
        parts.append(Pred(draw(_rels), 2)(Var(var), Var(child)))
        parts.append(Exists(Var(child), draw(_formula(child, depth + 1))))
    body = And(tuple(parts)) if len(parts) > 1 else parts[0]
    if draw(st.booleans()):
        body = Presup(draw(st.sampled_from(["the", "a"])), Var(var), body)
    return body


@settings(max_examples=60, deadline=None)
@given(_formula())
def test_round_trip_random_statements(body):
    t = simplify(Lam(Var("x"), body))
    assert from_string(to_string(t)) == t
    assert type_of(t) == ET
    assert normalize(t) == normalize(from_string(to_string(t)))


def test_entity_type_default():
    assert from_string("λx.mug(x)").var.type == E  # type: ignore[attr-defined]
