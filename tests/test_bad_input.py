"""Bad input of every kind gets one clear error naming the file, row or field (exit 2 from the commands), and
nothing already written is lost."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from lsp_torch.config import PROJECT_ROOT
from lsp_torch.data import load_corpus
from lsp_torch.errors import ConfigError, InputError
from lsp_torch.experiment import prepare, train
from lsp_torch.perception.scene import Perceiver
from lsp_torch.run_folder import RunFolderError
from tests.test_corpus import _write_corpus

CONF = str(PROJECT_ROOT / "conf")


def _cfg(overrides: list[str]):  # type: ignore[no-untyped-def]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("train", overrides=overrides)


def _scenes(root: Path) -> dict:
    return json.loads((root / "scenes.json").read_text())


def _not_utf8(root: Path) -> None:
    (root / "scenes.json").write_bytes(json.dumps(_scenes(root)).replace("ball", "b\u00e4ll").encode("latin-1"))


def _not_an_object(root: Path) -> None:
    (root / "scenes.json").write_text(json.dumps([1, 2]))


def _scene_not_an_object(root: Path) -> None:
    data = _scenes(root)
    data["scenes"]["2"] = "scene two"
    (root / "scenes.json").write_text(json.dumps(data))


def _bbox_of_two(root: Path) -> None:
    data = _scenes(root)
    data["scenes"]["1"]["objects"][1]["bbox"] = [3, 4]
    (root / "scenes.json").write_text(json.dumps(data))


CORPUS_CASES: list[tuple[str, Callable[[Path], None], str]] = [
    ("scenes.json not UTF-8", _not_utf8, r"scenes\.json: not UTF-8 text \(byte \d+"),
    ("scenes.json not an object", _not_an_object, r"scenes\.json: expected a JSON object"),
    ("a scene not an object", _scene_not_an_object, r"scene '2': expected an object, found str"),
    ("a bbox of two numbers", _bbox_of_two, r"scene '1': object 'o1': bbox must be four numbers .*\[3, 4\]"),
]


@pytest.mark.parametrize("name,damage,message", CORPUS_CASES, ids=[c[0] for c in CORPUS_CASES])
def test_a_damaged_scenes_file_is_named(tmp_path: Path, name: str, damage, message: str) -> None:  # type: ignore[no-untyped-def]
    root = _write_corpus(tmp_path / "c", ["1,1,the ball,", "2,2,the cube,"])
    damage(root)
    with pytest.raises(InputError, match=message):
        load_corpus(root)


def _truncated_jpeg(root: Path) -> None:
    noise = np.random.default_rng(0).integers(0, 255, (30, 40, 3), dtype=np.uint8)
    path = root / "stimuli_clean" / "1.png"
    path.write_bytes(cv2.imencode(".jpg", noise)[1].tobytes()[:-40])  # a JPEG cut short
    assert cv2.imread(str(path)) is not None  # which cv2.imread takes, with only a libjpeg warning


def _truncated_png(root: Path) -> None:
    data = (root / "stimuli_clean" / "1.png").read_bytes()
    (root / "stimuli_clean" / "1.png").write_bytes(data[:-12])


def _wrong_size(root: Path) -> None:
    cv2.imwrite(str(root / "stimuli_clean" / "1.png"), np.zeros((60, 80, 3), np.uint8))


IMAGE_CASES = [
    ("a truncated JPEG as the clean image", _truncated_jpeg, r"1\.png: image is cut short"),
    ("a truncated PNG", _truncated_png, r"1\.png: image (is cut short|cannot be read)"),
    ("an image of another size than scenes.json", _wrong_size, r"1\.png: image is 80x60 but scenes\.json says 40x30"),
]


@pytest.mark.parametrize("name,damage,message", IMAGE_CASES, ids=[c[0] for c in IMAGE_CASES])
def test_a_damaged_image_is_named(tmp_path: Path, name: str, damage, message: str) -> None:  # type: ignore[no-untyped-def]
    root = _write_corpus(tmp_path / "c", ["1,1,the ball,", "2,2,the cube,"])
    damage(root)
    corpus = load_corpus(root)
    with pytest.raises(InputError, match=message):
        Perceiver()(corpus.scenes["1"])


CONFIG_CASES = [
    ("trainer.epochs=-1", r"trainer\.epochs=-1: must be an integer >= 1"),
    ("trainer.epochs=abc", r"trainer\.epochs='abc': must be an integer >= 1"),
    ("trainer.lr=0", r"trainer\.lr=0: must be a number > 0"),
    ("trainer.l2=-1", r"trainer\.l2=-1: must be a number >= 0"),
    ("trainer.l2_relations=-1", r"trainer\.l2_relations=-1: must be a number >= 0"),
    ("trainer.optimizer=lbfgs", r"trainer\.optimizer='lbfgs': must be one of sgd, adagrad, adam"),
    ("folds=1", r"folds=1: must be an integer >= 2"),
    ("n_jobs=0", r"n_jobs=0: must be an integer >= 1"),
    ("torch_threads=0", r"torch_threads=0: must be an integer >= 1"),
    ("split=speaker", r"split='speaker': must be one of scene, participant"),
    ("fold_subset=[7]", r"fold_subset=\[7\]: must list fold indices between 0 and 4"),
    ("parser.beam=0", r"parser\.beam=0: must be an integer >= 1"),
]


@pytest.mark.parametrize("override,message", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_nonsense_config_is_refused_before_anything_loads(tmp_path: Path, override: str, message: str) -> None:
    cfg = _cfg(["data=gre3d3", f"data.root={tmp_path / 'no-such-corpus'}", override])  # would be a CorpusError
    with pytest.raises(ConfigError, match=message):
        train(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_more_folds_than_groups_is_refused_before_perception(small_corpus: Path, tmp_path: Path) -> None:
    cfg = _cfg(["data=gre3d3", f"data.root={small_corpus}", "folds=100", f"paths.cache_dir={tmp_path / 'cache'}"])
    with pytest.raises(ConfigError, match=r"folds=100: .* has 4 scene groups, so folds must be 2 to 4"):
        train(cfg, tmp_path / "run")
    assert not (tmp_path / "cache").exists()  # nothing was perceived


def test_a_corpus_without_a_usable_row_is_refused(tmp_path: Path) -> None:
    root = _write_corpus(tmp_path / "c", ["1,9,the ball,", "2,1,,"])
    cfg = _cfg(["data=gre3d3", f"data.root={root}", f"paths.cache_dir={tmp_path / 'cache'}"])
    with pytest.raises(InputError, match=r"no usable description \(2 rows skipped\)"):
        prepare(cfg)


def test_a_checkpoint_that_does_not_fit_is_named(small_corpus: Path, tmp_path: Path) -> None:
    """A checkpoint from another corpus under a folder whose fingerprint matches (copied by hand)."""
    base = ["trainer=fast", "folds=2", "fold_subset=[0]", "data=gre3d3", f"data.root={small_corpus}", "logger=none",
            f"paths.cache_dir={tmp_path / 'cache'}", "model.k_train=2", "model.k_test=2"]  # fmt: skip
    train(_cfg(base), tmp_path / "a")
    train(_cfg([*base, "seed=1"]), tmp_path / "b")
    (tmp_path / "a" / "fold0" / "model.pt").unlink()
    with pytest.raises(RunFolderError, match=r"seed: saved 0, asked 1"):  # another seed: the fingerprint says so
        train(_cfg([*base, "seed=1", "trainer.resume=true"]), tmp_path / "a")
    shutil.copy(tmp_path / "b" / "fold0" / "checkpoint.pt", tmp_path / "a" / "fold0" / "checkpoint.pt")
    with pytest.raises(InputError, match=r"checkpoint\.pt: this checkpoint does not fit the model being trained"):
        train(_cfg([*base, "trainer.resume=true"]), tmp_path / "a")


def _run(args: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=300)


def test_commands_exit_2_with_one_line(tmp_path: Path, small_corpus: Path) -> None:
    broken = _write_corpus(tmp_path / "broken", ["1,1,the ball,"])
    _not_utf8(broken)
    empty = _write_corpus(tmp_path / "empty", ["1,9,the ball,"])
    cases = [
        (["train.py", "trainer.epochs=-1", "data=gre3d3", "data.root=/no/such/corpus"], "trainer.epochs=-1"),
        (["train.py", "data=gre3d3", f"data.root={empty}", f"run_dir={tmp_path / 'r'}"], "no usable description"),
        (["evaluate.py", "task=oracle", "data=gre3d3", f"data.root={broken}"], "not UTF-8"),
        (["generate.py", f"run_dir={tmp_path}", "image=x.png", "x=abc", "y=3"], "x='abc': must be a number"),
        (["generate.py", f"run_dir={tmp_path / 'none'}", "scene=1", "target=o1"], "none"),
    ]
    for args, message in cases:
        run = _run(args)
        lines = [x for x in run.stderr.splitlines() if x.strip()]
        assert run.returncode == 2, (args, run.stderr[-1500:])
        assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], (args, run.stderr)




def test_the_server_refuses_large_bodies_and_quotes_little(client) -> None:  # type: ignore[no-untyped-def]
    c, interaction = client
    big = "x" * 10_000_000
    for body in ({"scene": 0, "segment": 0, "text": big}, {"scene": big, "segment": 0, "text": "a"}):
        r = c.post("/api/train", json=body)
        assert r.status_code == 413 and len(r.content) < 200 and "at most 16384" in r.text
    r = c.post("/api/train", json={"scene": "y" * 5000, "segment": 0, "text": "the mug"})
    assert r.status_code == 422 and len(r.content) < 400 and "5002 characters" in r.text
    assert interaction.learner.version == 0 and not interaction.log.records()
