"""Every training config composes and runs a fast epoch on a small corpus in the GRE3D3 layout; TensorBoard
event files hold the scalars, text, images and hparams."""

import json
import shutil
from dataclasses import replace

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf, open_dict
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from lsp_torch.config import PROJECT_ROOT
from lsp_torch.errors import ConfigError
from lsp_torch.experiment import model_settings, train, trainer_settings
from lsp_torch.learning.model import ModelSettings
from lsp_torch.learning.trainer import TrainerSettings
from lsp_torch.run_folder import RunFolderError

CONF = str(PROJECT_ROOT / "conf")


def on_corpus(root) -> list[str]:  # type: ignore[no-untyped-def]
    """Overrides that train on a GRE3D3-layout folder."""
    return ["data=gre3d3", f"data.root={root}"]
GROUPS = {
    "model": ["lsp", "lsp_det", "lsp_det_relational", "lsp_det_soft"],
    "solver": ["lp", "cvxpy", "highs", "milp"],
    "segmentation": ["auto", "oracle"],
    "trainer": ["default", "fast"],
    "logger": ["tensorboard", "none"],
    "experiment": ["oracle_boxes", "by_participant", "smoke", "explanation_labels", "shape_bias", "object_nouns",
                   "relation_words", "proximity", "exclusive_words", "relation_labels", "relation_thresholds",
                   "explanation_labels_long", "exclusive_labels_long"],
    "data": ["gre3d3", "synthetic"],
    "parser": ["default", "relation_prior", "locations"],
}


def assert_consistent(run) -> dict:  # type: ignore[no-untyped-def]
    """A run's metrics agree with its predictions: the accuracy is the weighted share of correct predictions,
    each counted correct exactly when it names the target alone, every held-out description counted."""
    m = json.loads((run / "metrics.json").read_text())
    preds = json.loads((run / "predictions.json").read_text())
    assert preds and all(p["correct"] == (p["predicted"] == [p["target"]]) for p in preds)
    weight = sum(p["weight"] for p in preds)
    assert m["examples"] == weight
    assert m["accuracy"] == pytest.approx(sum(p["weight"] for p in preds if p["correct"]) / weight)
    return m


def _cfg(overrides: list[str]):  # type: ignore[no-untyped-def]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("train", overrides=overrides)


@pytest.mark.parametrize("group,option", [(g, o) for g, opts in GROUPS.items() for o in opts])
def test_every_config_composes(group, option):
    cfg = _cfg([f"{group}={option}"])
    assert cfg.model.name and cfg.solver.name and cfg.trainer.epochs >= 1


def test_relation_words_are_the_object_nouns_with_competing_relations():
    nouns, relations = trainer_settings(_cfg(["experiment=object_nouns"])), trainer_settings(
        _cfg(["experiment=relation_words"]))
    assert relations.exclusivity.relations == 0.3 and nouns.exclusivity.relations == 0.0
    assert relations.object_kind == nouns.object_kind and relations.shape_bias == nouns.shape_bias
    assert nouns.object_kind.weight == 1.0 and nouns.shape_bias.ignore


def test_proximity_is_the_object_nouns_with_proximity_relation_features():
    nouns, proximity = _cfg(["experiment=object_nouns"]), _cfg(["experiment=proximity"])
    assert proximity.features.proximity_relations and not nouns.features.proximity_relations
    assert trainer_settings(proximity) == trainer_settings(nouns)


def test_exclusive_words_are_the_object_nouns_with_the_exclusivity_prior():
    nouns, words = trainer_settings(_cfg(["experiment=object_nouns"])), trainer_settings(
        _cfg(["experiment=exclusive_words"]))
    assert words.exclusivity.weight == 0.3 and nouns.exclusivity.weight == 0.0
    assert words.object_kind == nouns.object_kind and words.shape_bias == nouns.shape_bias


def test_relation_labels_are_the_exclusive_words_with_the_relation_labels_only():
    words, labels = trainer_settings(_cfg(["experiment=exclusive_words"])), trainer_settings(
        _cfg(["experiment=relation_labels"]))
    assert labels.explanation_labels.relations == 1.0 and labels.explanation_labels.categories == 0.0
    assert words.explanation_labels.relations == 0.0
    assert replace(labels, explanation_labels=words.explanation_labels) == words


def test_relation_thresholds_are_the_relation_labels_with_the_relations_calibrated_by_youden():
    labels, thresholds = trainer_settings(_cfg(["experiment=relation_labels"])), trainer_settings(
        _cfg(["experiment=relation_thresholds"]))
    assert labels.calibration.rounds == 0
    assert thresholds.calibration == replace(labels.calibration, rounds=2, categories=False, rule="youden")
    assert replace(thresholds, calibration=labels.calibration) == labels


def test_the_long_explanation_labels_are_the_explanation_labels_trained_twelve_times_as_long():
    labels, long = trainer_settings(_cfg(["experiment=explanation_labels"])), trainer_settings(
        _cfg(["experiment=explanation_labels_long"]))
    assert labels.epochs == 4 and long.epochs == 48
    assert replace(long, epochs=labels.epochs) == labels


def test_the_long_exclusive_labels_add_the_exclusivity_priors_after_half_the_epochs():
    long, exclusive = trainer_settings(_cfg(["experiment=explanation_labels_long"])), trainer_settings(
        _cfg(["experiment=exclusive_labels_long"]))
    assert long.exclusivity.weight == 0 and long.exclusivity.relations == 0
    assert exclusive.exclusivity == replace(long.exclusivity, weight=0.3, relations=0.3, margin=0.0, warmup=24)
    assert exclusive.exclusivity.warmup == exclusive.epochs // 2
    assert replace(exclusive, exclusivity=long.exclusivity) == long


def test_the_interactive_page_takes_an_experiments_priors():
    from lsp_torch.interactive.learner import OnlineSettings
    from lsp_torch.settings import settings_from

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("interact", overrides=["experiment=relation_words"])
    online = settings_from(OnlineSettings, cfg.online, cfg.parser, seed=cfg.seed)
    trained = trainer_settings(_cfg(["experiment=relation_words"]))
    assert (online.exclusivity, online.shape_bias, online.object_kind) == (trained.exclusivity, trained.shape_bias,
                                                                           trained.object_kind)  # fmt: skip
    assert online.object_kind.weight == 1.0 and online.exclusivity.relations == 0.3


def test_settings_defaults_are_the_configs():
    """The settings dataclasses hold no defaults of their own: a test, a notebook or the interactive learner that
    builds one with defaults gets what ``python train.py`` gets."""
    from lsp_torch.config import perceiver_from_cfg
    from lsp_torch.evaluation.generation import generation_settings
    from lsp_torch.generation.search import GenerationSettings
    from lsp_torch.interactive.learner import OnlineSettings
    from lsp_torch.perception.features import FeatureParams
    from lsp_torch.perception.rgbd import DepthParams
    from lsp_torch.perception.segmentation import SegmentationParams
    from lsp_torch.settings import settings_from

    cfg = _cfg([])
    assert TrainerSettings() == trainer_settings(cfg)
    assert ModelSettings() == model_settings(cfg)
    perceiver = perceiver_from_cfg(cfg)
    assert (SegmentationParams(), FeatureParams(), DepthParams()) == (perceiver.segmentation, perceiver.features,
                                                                      perceiver.depth)  # fmt: skip
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        interact, generate = compose("interact"), compose("generate", overrides=["run_dir=x"])
    assert GenerationSettings() == generation_settings(generate)  # the interactive page lowers two word counts
    assert OnlineSettings() == settings_from(OnlineSettings, interact.online, interact.parser, seed=interact.seed)


def test_a_setting_missing_from_the_config_is_an_error_not_a_hidden_default():
    from omegaconf import OmegaConf, open_dict

    from lsp_torch.errors import ConfigError

    cfg = _cfg([])
    with open_dict(cfg):
        del cfg.trainer["l2"]
    with pytest.raises(ConfigError, match=r"TrainerSettings.l2: not in the config \(looked in trainer\)"):
        trainer_settings(cfg)
    with pytest.raises(ConfigError, match="TrainerSettings.epochs='four': must be int"):
        trainer_settings(OmegaConf.merge(_cfg([]), {"trainer": {"epochs": "four"}}))


def test_hparams_search_composes():
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("train", overrides=["hparams_search=optuna"], return_hydra_config=True)
    assert "trainer.lr" in cfg.hydra.sweeper.params
    assert cfg.dev_folds == 4  # a sweep chooses on development folds, never on the folds it reports


def test_development_folds_train_and_report_inside_the_training_part(small_corpus, tmp_path):
    """dev_folds=2 on two folds of four scene groups: fold 0 trains on one of its two training groups and
    reports on the other; the two groups it holds out for testing appear nowhere."""
    common = ["trainer=fast", "folds=2", "fold_subset=[0]", *on_corpus(small_corpus), "logger=none",
              f"paths.cache_dir={tmp_path / 'cache'}"]  # fmt: skip
    m = train(_cfg([*common, "dev_folds=2"]), tmp_path / "dev")
    assert m["dev_folds"] == 2 and m["examples"] == 12
    blob = torch.load(tmp_path / "dev" / "fold0" / "model.pt", weights_only=False)
    test_run = train(_cfg(common), tmp_path / "test")
    test_blob = torch.load(tmp_path / "test" / "fold0" / "model.pt", weights_only=False)
    assert test_run["dev_folds"] == 0 and test_run["examples"] == 24
    assert not set(blob["test_scenes"]) & set(test_blob["test_scenes"]) and len(blob["test_scenes"]) == 2
    assert not set(blob["held_out"]) & set(test_blob["held_out"])
    with pytest.raises(RunFolderError, match="dev_folds: saved 2, asked 0"):  # a development model never reports
        train(_cfg(common), tmp_path / "dev")


def test_more_inner_splits_extend_a_development_run_without_retraining_it(small_corpus, tmp_path):
    """dev_splits=2 on a dev_folds=2 run: fold 0 is the run's own (loaded, not retrained), fold 2 holds out fold
    0's other training group, and the metrics pool both."""
    common = ["trainer=fast", "folds=2", *on_corpus(small_corpus), "logger=none", "dev_folds=2",
              f"paths.cache_dir={tmp_path / 'cache'}"]  # fmt: skip
    train(_cfg([*common, "fold_subset=[0]"]), tmp_path / "dev")
    first = (tmp_path / "dev" / "fold0" / "model.pt").stat().st_mtime_ns
    m = train(_cfg([*common, "dev_splits=2", "fold_subset=[0,2]"]), tmp_path / "dev")
    assert (tmp_path / "dev" / "fold0" / "model.pt").stat().st_mtime_ns == first
    assert m["dev_splits"] == 2 and len(m["per_fold"]) == 2 and m["examples"] == 24
    held = [set(torch.load(tmp_path / "dev" / f"fold{i}" / "model.pt", weights_only=False)["held_out"]) for i in (0, 2)]
    assert len(held[0]) == len(held[1]) == 1 and not held[0] & held[1]
    with pytest.raises(ConfigError, match="fold_subset=\\[4\\]: must list fold indices between 0 and 3"):
        train(_cfg([*common, "dev_splits=2", "fold_subset=[4]"]), tmp_path / "dev")


@pytest.mark.parametrize("model", GROUPS["model"])
def test_every_model_runs_a_fast_epoch(model, small_corpus, tmp_path):
    cfg = _cfg([f"model={model}", "trainer=fast", "folds=2", "fold_subset=[0]", *on_corpus(small_corpus),
                "logger=none", f"paths.cache_dir={tmp_path / 'cache'}"])  # fmt: skip
    m = train(cfg, tmp_path / "run")
    assert m["accuracy"] == assert_consistent(tmp_path / "run")["accuracy"]
    assert m["examples"] == 24  # fold 0 holds out half of the 48 descriptions
    assert (tmp_path / "run" / "fold0" / "model.pt").is_file()
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["model"] == model


@pytest.mark.parametrize("solver", ["cvxpy", "highs", "milp"])
def test_other_solvers_run_a_fast_epoch(solver, small_corpus, tmp_path):
    cfg = _cfg([f"solver={solver}", "trainer=fast", "folds=2", "fold_subset=[0]", *on_corpus(small_corpus),
                "logger=none", f"paths.cache_dir={tmp_path / 'cache'}", "model.k_train=2",
                "model.k_test=2"])  # fmt: skip
    torch.set_num_threads(2)
    m = train(cfg, tmp_path / "run")
    assert m["accuracy"] == assert_consistent(tmp_path / "run")["accuracy"] and m["examples"] == 24
    assert torch.get_num_threads() == 1  # torch_threads, in the training process too (not only fold workers)


def test_tensorboard_events_hold_scalars_text_images_and_hparams(small_corpus, tmp_path):
    cfg = _cfg(["trainer=fast", "trainer.eval_every=1", "folds=2", "fold_subset=[0]", *on_corpus(small_corpus),
                "logger.images=2", f"paths.cache_dir={tmp_path / 'cache'}"])  # fmt: skip
    train(cfg, tmp_path / "run")
    fold = EventAccumulator(str(tmp_path / "run" / "tensorboard" / "fold0"), size_guidance={"images": 0})
    fold.Reload()
    tags = fold.Tags()
    for tag in ("loss/hinge", "accuracy/train", "accuracy/heldout", "inference/lp_integral_rate",
                "inference/presupposition_relaxed", "inference/solve_seconds", "inference/candidates_unrelaxed",
                "resources/peak_rss_mb"):  # fmt: skip
        assert tag in tags["scalars"], tag
    assert fold.Scalars("resources/peak_rss_mb")[-1].value > 50  # torch alone holds more than 50 MB
    assert tags["images"] and any("parses" in t for t in tags["tensors"])
    run = EventAccumulator(str(tmp_path / "run" / "tensorboard"))
    run.Reload()
    plugins = run.PluginTagToContent("hparams")
    assert plugins, "no hparams summary"
    assert any(t.startswith("hparam/accuracy") for t in run.Tags()["scalars"])


def test_resume_continues_after_interruption(small_corpus, tmp_path):
    base = ["trainer.epochs=2", "trainer.eval_every=0", "trainer.progress=false", "folds=2", "fold_subset=[0]",
            *on_corpus(small_corpus), "logger=none", f"paths.cache_dir={tmp_path / 'cache'}"]  # fmt: skip
    full = train(_cfg(base), tmp_path / "full")
    train(_cfg([*base, "trainer.epochs=1"]), tmp_path / "cut")
    (tmp_path / "cut" / "fold0" / "model.pt").unlink()  # as if killed before the fold finished
    resumed = train(_cfg([*base, "trainer.resume=true"]), tmp_path / "cut")
    assert resumed["accuracy"] == full["accuracy"]
    shutil.rmtree(tmp_path / "full")


@pytest.mark.slow
def test_sweep_runs_through_the_joblib_launcher(small_corpus, tmp_path):
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "train.py", "-m", "model=lsp,lsp_det", "trainer=fast", "folds=2", "fold_subset=[0]",
         "n_jobs=1", "logger=none", *on_corpus(small_corpus), f"paths.cache_dir={tmp_path / 'cache'}",
         f"hydra.sweep.dir={tmp_path / 'multirun'}"],
        cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    metrics = sorted((tmp_path / "multirun").glob("*/metrics.json"))
    assert len(metrics) == 2
    assert {json.loads(m.read_text())["model"] for m in metrics} == {"lsp", "lsp_det"}
    assert "joblib" in (tmp_path / "multirun" / "multirun.yaml").read_text()


@pytest.mark.slow
def test_sweep_runs_on_a_local_ray_cluster(small_corpus, tmp_path):
    """The Ray launcher (cluster extra) starts a local cluster and runs the four jobs of a 2 x 2 sweep on it."""
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "train.py", "-m", "hydra/launcher=ray_local", "experiment=smoke", "model=lsp,lsp_det",
         "seed=0,1", "folds=2", "n_jobs=1", "logger=none", *on_corpus(small_corpus),
         f"paths.cache_dir={tmp_path / 'cache'}", f"hydra.sweep.dir={tmp_path / 'multirun'}"],
        cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=1200,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    metrics = sorted((tmp_path / "multirun").glob("*/metrics.json"))
    assert len(metrics) == 4
    assert sorted(json.loads(m.read_text())["model"] for m in metrics) == ["lsp", "lsp", "lsp_det", "lsp_det"]
    assert sorted(m.parent.name.split("seed=")[1][0] for m in metrics) == ["0", "0", "1", "1"]
    for m in metrics:
        assert_consistent(m.parent)
    assert "hydra_ray_launcher" in (tmp_path / "multirun" / "multirun.yaml").read_text()


@pytest.mark.parametrize("launcher", ["local", "ray_local", "ray_cluster", "slurm"])
def test_every_launcher_composes(launcher):
    """Each sweep launcher's config composes with train.yaml (a joblib-only key there once broke the others)."""
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "train.py", f"hydra/launcher={launcher}", "--cfg", "hydra"],
                         cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert "_target_: hydra_plugins" in run.stdout


def test_a_variant_trained_for_an_evaluation_gets_every_setting_it_was_given():
    """``evaluate.py features.mask_relations=true segmentation.params.color_step=10 ...`` trains its variants with
    those settings (they were dropped before: the variant was trained on other features than it was tested on)."""
    from lsp_torch.evaluation.denotation import _variant_cfg

    given = ["data=gre3d3", "features.mask_relations=true", "segmentation.params.color_step=10", "parser.beam=7",
             "trainer.exclusivity.weight=0.3", "trainer.resume=true", "parser.rules=[forward_application]"]
    variant = _variant_cfg(_evaluate(given), "lsp")
    assert variant.model.name == "lsp" and variant.features.mask_relations is True
    assert variant.segmentation.params.color_step == 10 and variant.parser.beam == 7
    assert list(variant.parser.rules) == ["forward_application"] and variant.trainer.exclusivity.weight == 0.3
    assert variant.trainer.resume is True  # an interrupted evaluation continues the folds it was training
    plain = _variant_cfg(_evaluate(["data=gre3d3"]), "lsp")
    assert plain.features.mask_relations is False and plain.segmentation.params.color_step == 18
    assert plain.trainer.resume is False and plain.trainer.overwrite is False
    assert plain.n_jobs == 2 and _variant_cfg(_evaluate(["data=gre3d3", "n_jobs=1"]), "lsp").n_jobs == 1  # in a sweep


def test_a_variant_gets_the_parse_weights_of_the_parser_it_was_given():
    """``evaluate.py parser=relation_prior``: the parse features' names (``type:ADP:(N\\N)/NP``) are no override
    path, so the variant's config failed to compose before; now it holds the evaluation's weights, new ones too."""
    from lsp_torch.evaluation.denotation import _variant_cfg

    evaluation = _evaluate(["data=gre3d3", "parser=relation_prior", "parser.locations=true"])
    assert len(evaluation.parser.init_weights) == 5
    with open_dict(evaluation.parser.init_weights):
        evaluation.parser.init_weights["type:NOUN:((N\\N)\\((N\\N)/NP))\\(NP/N)"] = 0.5
    variant = _variant_cfg(evaluation, "lsp_det")
    assert OmegaConf.to_container(variant.parser.init_weights) == OmegaConf.to_container(evaluation.parser.init_weights)
    assert variant.parser.locations is True
    assert dict(_variant_cfg(_evaluate(["data=gre3d3"]), "lsp").parser.init_weights) == {"skip": -1.0}


def _evaluate(overrides: list[str]):  # type: ignore[no-untyped-def]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("evaluate", overrides=["task=all_objects", *overrides])
