"""Predictions are a function of (model, input): the same whatever was solved before, in whatever order, by
whichever back end; a resumed run reports what an uninterrupted one reports."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from lsp_torch.config import PROJECT_ROOT
from lsp_torch.experiment import load_fold_model, prepare, train
from lsp_torch.inference.ilp import ProblemKind, build_structure
from lsp_torch.inference.solve import SOLVERS, _milp_scipy, canonical, make_solver
from lsp_torch.learning.data import make_instances
from lsp_torch.learning.trainer import evaluate_instances
from lsp_torch.semantics.graph import compile_graph
from lsp_torch.semantics.notation import from_string

CONF = str(PROJECT_ROOT / "conf")


def _cfg(overrides: list[str]):  # type: ignore[no-untyped-def]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("train", overrides=overrides)


@pytest.fixture(scope="module")
def fold_run(tmp_path_factory):  # type: ignore[no-untyped-def]
    """A fold model of 30 synthetic scenes, where "there is an orange cup on the table" has tied optima (with
    ``solver=highs`` the old warm-started path answered it by what it had solved last)."""
    tmp = tmp_path_factory.mktemp("det")
    cfg = _cfg(["trainer=fast", "folds=2", "fold_subset=[0]", "data=synthetic", "data.generator.scenes=30",
                "n_jobs=1", "logger=none", f"paths.cache_dir={tmp / 'cache'}"])  # fmt: skip
    train(cfg, tmp / "run")
    corpus, perceived, folds = prepare(cfg)
    test = make_instances(corpus, folds[0].test, perceived)
    others = make_instances(corpus, folds[0].train, perceived)
    return tmp / "run", test, others, {sid: p.features for sid, p in perceived.items()}


def _predicted(result: dict) -> dict[tuple[str, str], list[int]]:
    return {(p["scene"], p["text"]): p["predicted"] for p in result["predictions"]}


@pytest.mark.parametrize("solver", ["lp", "highs", "cvxpy", "milp"])
def test_predictions_do_not_depend_on_order_or_earlier_solves(fold_run, solver: str) -> None:  # type: ignore[no-untyped-def]
    run, test, others, features = fold_run
    model, _ = load_fold_model(run, 0, solver)
    first = _predicted(evaluate_instances(model, test, features))
    evaluate_instances(model, others, features)  # unrelated solves on the same structures
    again = _predicted(evaluate_instances(model, test[::-1], features))
    rng = np.random.default_rng(1)
    shuffled = _predicted(evaluate_instances(model, [test[i] for i in rng.permutation(len(test))], features))
    fresh = _predicted(evaluate_instances(load_fold_model(run, 0, solver)[0], test, features))
    assert first == again == shuffled == fresh


def test_every_back_end_predicts_the_same(fold_run) -> None:  # type: ignore[no-untyped-def]
    run, test, _, features = fold_run
    by_solver = {s: _predicted(evaluate_instances(load_fold_model(run, 0, s)[0], test, features))
                 for s in ("lp", "highs", "milp")}  # fmt: skip
    assert by_solver["lp"] == by_solver["highs"] == by_solver["milp"]


def test_ties_go_to_the_lowest_index_optimum() -> None:
    """'a cube' among three equally scored cubes: every back end answers the first, whatever it solved last."""
    graph = compile_graph(from_string("λx.a{x|cube(x)}"))
    s, cats, rels = build_structure(graph, 3, ProblemKind.PREDICT, "literal", one_object=True)
    tied = np.ones((len(cats), 3))
    for name in SOLVERS:
        if name == "naive":
            continue
        solver = make_solver(name)
        solver.solve(s, np.array([[-1.0, -1.0, 5.0]]), np.zeros((len(rels), 3, 3)))  # leaves a warm basis on o2
        sol = solver.solve(s, tied, np.zeros((len(rels), 3, 3)))
        sol = solver.canonical(s, tied, np.zeros((len(rels), 3, 3)), sol)
        assert sol.root(s).tolist() == [1.0, 0.0, 0.0], name
    c = s.objective(tied, np.zeros((len(rels), 3, 3)), None)
    x = _milp_scipy(s, c, s.rhs_eq(None))
    assert float(c @ canonical(s, c, s.rhs_eq(None), x)) == pytest.approx(float(c @ x))  # still optimal


def test_a_resumed_run_reports_what_an_uninterrupted_one_does(small_corpus: Path, tmp_path: Path) -> None:
    base = ["trainer.epochs=2", "trainer.eval_every=1", "trainer.progress=false", "folds=2", "fold_subset=[0]",
            "data=gre3d3", f"data.root={small_corpus}", "logger=none",
            f"paths.cache_dir={tmp_path / 'cache'}"]  # fmt: skip
    train(_cfg(base), tmp_path / "full")
    train(_cfg([*base, "trainer.epochs=1"]), tmp_path / "cut")
    (tmp_path / "cut" / "fold0" / "model.pt").unlink()  # as if killed before the fold finished
    train(_cfg([*base, "trainer.resume=true"]), tmp_path / "cut")
    for name in ("metrics.json", "predictions.json"):
        assert json.loads((tmp_path / "cut" / name).read_text()) == json.loads((tmp_path / "full" / name).read_text())
