import json
import logging
import shutil
from pathlib import Path

import pytest

from lsp_torch.data import CorpusError, load_corpus, make_folds
from lsp_torch.errors import ConfigError
from lsp_torch.perception.scene import Perceiver


def _scene(sid: str, group: str) -> dict:
    return {"image": f"{sid}.jpg", "width": 40, "height": 30, "arrow_tip": [5, 5], "target": "o0", "group": group,
            "objects": [{"id": "o0", "type": "ball", "color": "red", "size": "small", "bbox": [1, 1, 10, 10]},
                        {"id": "o1", "type": "cube", "color": "blue", "size": "large", "bbox": [20, 5, 15, 15]}],
            "relations": [["o0", "next-to", "o1"]]}  # fmt: skip


def _write_corpus(root: Path, rows: list[str], header: str = "subjid,sceneid,desc,pattern") -> Path:
    import cv2
    import numpy as np

    (root / "stimuli_clean").mkdir(parents=True)
    (root / "stimuli").mkdir()
    scenes = {"1": _scene("1", "a"), "2": _scene("2", "b")}
    (root / "scenes.json").write_text(json.dumps({"corpus": "tiny", "scenes": scenes}))
    for sid in scenes:
        cv2.imwrite(str(root / "stimuli_clean" / f"{sid}.png"), np.zeros((30, 40, 3), np.uint8))
    text = "\r".join([header, *rows]) + "\r"
    (root / "descriptions.csv").write_bytes(text.encode("latin-1"))
    return root


def test_reads_latin1_and_mac_line_endings_without_schema(tmp_path):
    root = _write_corpus(tmp_path / "c", ["1,1,the red ball,tg_col tg_type", "2,2,caf\u00e9 cube,tg_type"])
    c = load_corpus(root)
    assert [e.text for e in c.examples] == ["the red ball", "caf\u00e9 cube"]
    assert c.examples[0].participant == "1" and c.examples[0].target == "o0"
    assert c.examples[0].row == 2


def test_bad_rows_are_skipped_counted_and_named(tmp_path, caplog):
    root = _write_corpus(tmp_path / "c", ["1,1,ok ball,", "1,99,unknown scene,", "2,2,,", '3,2,"quoted, comma",'])
    with caplog.at_level(logging.WARNING):
        c = load_corpus(root)
    assert [e.text for e in c.examples] == ["ok ball", "quoted, comma"]
    assert [s.row for s in c.skipped] == [3, 4]
    assert "row 3" in caplog.text and "unknown scene '99'" in caplog.text and "row 4" in caplog.text


def test_missing_image_is_an_error_naming_the_file(tmp_path):
    root = _write_corpus(tmp_path / "c", ["1,1,ball,"])
    (root / "stimuli_clean" / "2.png").unlink()
    with pytest.raises(CorpusError, match=r"stimuli_clean/2\.png"):
        load_corpus(root)


def test_unreadable_image_is_an_error_naming_the_file(tmp_path):
    root = _write_corpus(tmp_path / "c", ["1,1,ball,"])
    (root / "stimuli_clean" / "1.png").write_bytes(b"not a png")
    c = load_corpus(root)
    with pytest.raises(CorpusError, match=r"1\.png.*cannot be read"):
        Perceiver()(c.scenes["1"])


def test_missing_column_is_named(tmp_path):
    root = _write_corpus(tmp_path / "c", ["1,1,ball"], header="subjid,sceneid,words")
    with pytest.raises(CorpusError, match="desc"):
        load_corpus(root)


def test_gre3d3_loads(gre3d3):
    assert len(gre3d3) == 630 and len(gre3d3.scenes) == 20 and not gre3d3.skipped
    assert sum(e.relational for e in gre3d3.examples) == 224
    assert any("teh" in e.text for e in gre3d3.examples)  # raw text, typos kept


@pytest.mark.parametrize("split", ["scene", "participant"])
def test_folds_are_deterministic_disjoint_and_cover(gre3d3, split):
    a, b = make_folds(gre3d3, split, 5, seed=3), make_folds(gre3d3, split, 5, seed=3)
    assert a == b
    tested = sorted(i for f in a for i in f.test)
    assert tested == list(range(len(gre3d3)))
    for f in a:
        assert not set(f.train) & set(f.test)


def test_scene_folds_hold_out_whole_groups(gre3d3):
    for f in make_folds(gre3d3, "scene", 5, seed=0):
        train_groups = {gre3d3.scenes[gre3d3.examples[i].scene_id].group for i in f.train}
        test_groups = {gre3d3.scenes[gre3d3.examples[i].scene_id].group for i in f.test}
        assert not train_groups & test_groups
    assert make_folds(gre3d3, "scene", 5, seed=0) != make_folds(gre3d3, "scene", 5, seed=1)


@pytest.mark.parametrize("split", ["scene", "participant"])
def test_development_folds_lie_inside_the_training_part(gre3d3, split):
    """Each development fold trains and tests on the fold's training part only, in disjoint units, and its
    test part is a quarter of those units; the test folds themselves stay as they were."""
    outer, dev = make_folds(gre3d3, split, 5, seed=0), make_folds(gre3d3, split, 5, seed=0, dev_folds=4)
    assert make_folds(gre3d3, split, 5, seed=0, dev_folds=0) == outer
    unit = (lambda i: gre3d3.scenes[gre3d3.examples[i].scene_id].group) if split == "scene" else (
        lambda i: gre3d3.examples[i].participant)
    for o, d in zip(outer, dev, strict=True):
        assert set(d.train) | set(d.test) == set(o.train) and not set(d.test) & set(o.test)
        assert not {unit(i) for i in d.train} & {unit(i) for i in d.test}
        assert set(d.held_out) == {unit(i) for i in d.test}
        units = len({unit(i) for i in o.train})
        assert len(d.held_out) in (units // 4, units // 4 + 1)
    assert [d.held_out for d in dev] != [d.held_out for d in make_folds(gre3d3, split, 5, seed=1, dev_folds=4)]
    with pytest.raises(ConfigError, match="dev_folds=9: a fold of .* trains on 8 scene groups"):
        make_folds(gre3d3, "scene", 5, seed=0, dev_folds=9)


def test_a_full_inner_cross_validation_holds_out_every_training_unit_once_a_fold(gre3d3):
    """dev_splits=4 of dev_folds=4: fold j*5+f holds out inner split j of test fold f, the four splits of a fold
    cover its training scene groups exactly once, the first five folds are dev_splits=1's, and no split ever
    holds out a test group of its fold."""
    outer = make_folds(gre3d3, "scene", 5, seed=0)
    one = make_folds(gre3d3, "scene", 5, seed=0, dev_folds=4)
    full = make_folds(gre3d3, "scene", 5, seed=0, dev_folds=4, dev_splits=4)
    assert [f.index for f in full] == list(range(20)) and full[:5] == one
    for o in outer:
        splits = [full[j * 5 + o.index] for j in range(4)]
        held = [g for d in splits for g in d.held_out]
        assert sorted(held) == sorted({gre3d3.scenes[gre3d3.examples[i].scene_id].group for i in o.train})
        for d in splits:
            assert set(d.train) | set(d.test) == set(o.train) and not set(d.train) & set(d.test)
    for bad, match in ((5, "dev_splits=5: must be 1 to dev_folds=4"), (0, "dev_splits=0")):
        with pytest.raises(ConfigError, match=match):
            make_folds(gre3d3, "scene", 5, seed=0, dev_folds=4, dev_splits=bad)
    with pytest.raises(ConfigError, match="only development folds have inner splits"):
        make_folds(gre3d3, "scene", 5, seed=0, dev_splits=2)


def test_other_corpus_in_layout_reads_the_same(tmp_path, gre3d3_root):
    copy = tmp_path / "copy"
    shutil.copytree(gre3d3_root, copy)
    assert len(load_corpus(copy)) == 630
