"""The interactive system: the API and its guards, durable logging, online learning, resumption, concurrency,
and teaching from an empty model (the browser end-to-end tests are in test_interactive_browser.py)."""

from __future__ import annotations

import json
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient
from hydra import compose, initialize_config_dir

from lsp_torch.config import PROJECT_ROOT, corpus_from_cfg
from lsp_torch.data.interactions import LOG_FILE, InteractionLog, load_interactions
from lsp_torch.interactive.app import build_interaction, create_app
from tests.conftest import interact_cfg

CONF = str(PROJECT_ROOT / "conf")


def _lines(path: Path) -> list[dict]:
    return [json.loads(x) for x in path.read_text().splitlines() if x.strip()]


def test_page_and_scene_api(client) -> None:  # type: ignore[no-untyped-def]
    c, _ = client
    assert "Please describe what you are pointing at." in c.get("/").text
    info = c.get("/api/scenes/0").json()
    assert info["count"] == 6 and info["segments"] and info["tracks"]
    png = c.get("/api/scenes/0/image")
    assert png.status_code == 200 and png.content[:4] == b"\x89PNG"


def test_bad_requests_get_4xx_with_a_message_and_change_nothing(client, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    c, interaction = client
    bad = [
        ("/api/train", {"scene": 99, "segment": 0, "text": "the mug"}, 404, "no scene 99"),
        ("/api/train", {"scene": 0, "segment": 42, "text": "the mug"}, 404, "no segment 42"),
        ("/api/train", {"scene": 0, "segment": 0, "text": "   "}, 400, "empty description"),
        ("/api/train", {"scene": 0, "segment": 0, "text": "mug " * 100}, 413, "at most 300"),
        ("/api/train", {"scene": "zero", "segment": 0, "text": "the mug"}, 422, "scene"),
        ("/api/describe", {"scene": -1, "segment": 0}, 404, "no scene -1"),
        ("/api/point", {"scene": 0, "track": "../../etc/passwd"}, 404, "no track"),
    ]
    for path, body, status, message in bad:
        r = c.post(path, json=body)
        assert r.status_code == status, (path, body, r.text)
        assert message in json.dumps(r.json())
    assert c.get("/api/scenes/17").status_code == 404
    assert c.get("/static/../../pyproject.toml").status_code == 404  # nothing outside the routes is served
    assert c.get("/api/speech/nope").status_code == 404
    assert not (tmp_path / "log" / LOG_FILE).exists() or not _lines(tmp_path / "log" / LOG_FILE)
    assert interaction.learner.version == 0


def test_training_logs_first_replies_and_the_model_changes(client, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    c, interaction = client
    before = c.get("/api/status").json()
    r = c.post("/api/train", json={"scene": 0, "segment": 0, "text": "the  red mug"})
    assert r.status_code == 200 and r.json()["reply"] == "Training my model on the text, “the red mug”"
    records = _lines(tmp_path / "log" / LOG_FILE)
    assert [x["text"] for x in records] == ["the red mug"] and not records[0]["discarded"]
    assert interaction.learner.wait(120)
    after = c.get("/api/status").json()
    assert after["version"] == before["version"] + 1 and after["learned"] == records[0]["seq"]
    assert after["checksum"] != before["checksum"] and after["predicates"] > before["predicates"]
    assert (tmp_path / "log" / "model.pt").is_file()
    r = c.post("/api/train", json={"scene": 1, "segment": 0, "text": "Nothing."})
    assert r.json()["discarded"] and _lines(tmp_path / "log" / LOG_FILE)[-1]["discarded"]
    assert interaction.learner.wait(60) and c.get("/api/status").json()["version"] == after["version"]
    d = c.post("/api/describe", json={"scene": 0, "segment": 0})
    assert d.status_code == 200 and d.json()["reply"]


def test_replaying_a_skeleton_track_applies_the_15_frame_rule(client) -> None:  # type: ignore[no-untyped-def]
    c, interaction = client
    info = c.get("/api/scenes/0").json()
    results = [c.post("/api/point", json={"scene": 0, "track": t}).json() for t in info["tracks"]]
    fired = [r for r in results if r["segment"] is not None]
    assert fired, results
    for r in fired:
        assert r["fired_at"] >= 15 and len(r["rays"]) == len(r["hits"])
        run = r["hits"][r["fired_at"] - 15 : r["fired_at"] + 1]
        assert run == [r["segment"]] * 16


def test_interaction_log_is_a_corpus_for_train_py(client, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    c, interaction = client
    for k, text in enumerate(["the green mug", "a blue box", "nothing"]):
        c.post("/api/train", json={"scene": k, "segment": 0, "text": text})
    corpus = load_interactions(tmp_path / "log")
    assert [e.text for e in corpus.examples] == ["the green mug", "a blue box"]
    ex = corpus.examples[0]
    assert ex.target == "s0" and corpus.scene_of(ex).clean_image.is_file() and corpus.scene_of(ex).depth_image
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("train", overrides=["data=interactions", f"data.root={tmp_path / 'log'}"])
    assert len(corpus_from_cfg(cfg)) == 2


def test_a_restart_resumes_from_the_checkpoint_and_the_log(tmp_path: Path) -> None:
    cfg = interact_cfg(tmp_path)
    first = build_interaction(cfg)
    for k in range(3):
        first.train(_req(k % 2, 0, f"the {['red', 'green', 'blue'][k]} mug"))
    assert first.learner.wait(120)
    version, learned = first.learner.version, first.learner.learned
    first.learner.stop()
    # a record logged but never learned (the process died before the worker took it)
    InteractionLog(tmp_path / "log").append({"scene": first.source.get(0).key, "segment": 1, "text": "a yellow can",
                                             "discarded": False, "point": [0, 0]})  # fmt: skip
    second = build_interaction(cfg)
    assert second.learner.wait(120)
    assert second.learner.learned == learned + 1 and second.learner.version == version + 1
    assert len(second.learner.replay) == 4
    second.learner.stop()


def _req(scene: int, segment: int, text: str):  # type: ignore[no-untyped-def]
    from lsp_torch.interactive.app import TrainRequest

    return TrainRequest(scene=scene, segment=segment, text=text)


def test_a_torn_last_record_is_dropped_and_the_log_goes_on(tmp_path: Path) -> None:
    log = InteractionLog(tmp_path)
    log.append({"text": "a"})
    with (tmp_path / LOG_FILE).open("ab") as fh:
        fh.write(b'{"seq": 2, "text": "half')  # killed mid-write
    again = InteractionLog(tmp_path)
    assert [r["text"] for r in again.records()] == ["a"]
    again.append({"text": "b"})
    assert [r["text"] for r in again.records()] == ["a", "b"] and [r["seq"] for r in again.records()] == [1, 2]


def test_100_concurrent_training_posts_are_all_logged_once(client, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    c, interaction = client
    lock = threading.Lock()
    replies = []

    def post(k: int) -> None:
        r = c.post("/api/train", json={"scene": k % 6, "segment": 0, "text": f"the mug number {k}"})
        with lock:
            replies.append(r.status_code)

    with ThreadPoolExecutor(16) as pool:
        list(pool.map(post, range(100)))
    records = _lines(tmp_path / "log" / LOG_FILE)
    assert replies.count(200) == 100 and len(records) == 100
    assert len({r["id"] for r in records}) == 100 and sorted(r["seq"] for r in records) == list(range(1, 101))
    assert sorted(r["text"] for r in records) == sorted(f"the mug number {k}" for k in range(100))


@pytest.mark.slow
def test_teaching_20_examples_from_an_empty_model_beats_random(tmp_path: Path) -> None:
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("interact", overrides=["data=gre3d3", f"log_dir={tmp_path / 'log'}", "speak=false",
                                             f"paths.cache_dir={tmp_path / 'cache'}", "seed=0"])  # fmt: skip
    interaction = build_interaction(cfg)
    corpus = corpus_from_cfg(cfg)
    source = interaction.source
    index = {s.id: i for i, s in enumerate(source.scenes)}
    groups = sorted({s.group for s in corpus.scenes.values()})
    held_groups = set(groups[::5])  # a fifth of the scene groups never taught
    rng = np.random.default_rng(0)
    taught = [e for e in corpus.examples if corpus.scenes[e.scene_id].group not in held_groups]
    for e in [taught[i] for i in rng.choice(len(taught), 20, replace=False)]:
        s = source.get(index[e.scene_id])
        interaction.train(_req(s.index, s.perceived.segment_of(e.target), e.text))
    assert interaction.learner.wait(600) and interaction.learner.version == 20
    test = [e for e in corpus.examples if corpus.scenes[e.scene_id].group in held_groups]
    right = 0
    for e in test:
        s = source.get(index[e.scene_id])
        right += interaction.learner.predict(s.key, e.text) == [s.perceived.segment_of(e.target)]
    accuracy = right / len(test)
    interaction.learner.stop()
    print(f"held-out accuracy after 20 examples: {accuracy:.3f} on {len(test)}")
    assert accuracy > 0.6, accuracy  # random picks one of three objects (0.333); measured 0.95


def test_descriptions_are_spoken_through_espeak_ng_when_installed(tmp_path: Path) -> None:
    import shutil

    if not shutil.which("espeak-ng"):
        pytest.skip("espeak-ng is not installed (make test installs it)")
    interaction = build_interaction(interact_cfg(tmp_path, "speak=true"))
    with TestClient(create_app(interaction)) as c:
        for k in range(6):
            c.post("/api/train", json={"scene": k, "segment": 0, "text": "the mug"})
        assert interaction.learner.wait(120)
        d = c.post("/api/describe", json={"scene": 0, "segment": 0}).json()
        assert d["text"] and d["audio"].startswith("/api/speech/")
        wav = c.get(d["audio"])
        assert wav.status_code == 200 and wav.content[:4] == b"RIFF"
    interaction.learner.stop()


def test_sources_image_folder_and_rgbd_frames(tmp_path: Path, gre3d3_root: Path, synthetic_scene_dir) -> None:  # type: ignore[no-untyped-def]
    import shutil

    images = tmp_path / "images"
    images.mkdir()
    for sid in ("1", "2"):
        shutil.copy(gre3d3_root / "stimuli_clean" / f"{sid}.png", images / f"scene{sid}.png")
    interaction = build_interaction(interact_cfg(tmp_path, "source=images", f"source_root={images}",
                                                 f"log_dir={tmp_path / 'log_images'}"))  # fmt: skip
    with TestClient(create_app(interaction)) as c:
        info = c.get("/api/scenes/1").json()
        assert info["count"] == 2 and len(info["segments"]) == 3 and not info["tracks"]
        assert c.post("/api/train", json={"scene": 1, "segment": 2, "text": "the blue cube"}).status_code == 200
    interaction.learner.stop()
    interaction = build_interaction(interact_cfg(tmp_path, "source=rgbd", f"source_root={synthetic_scene_dir}",
                                                 f"log_dir={tmp_path / 'log_rgbd'}"))  # fmt: skip
    with TestClient(create_app(interaction)) as c:
        info = c.get("/api/scenes/0").json()
        assert info["count"] == 2 and len(info["segments"]) >= 3
        assert c.post("/api/train", json={"scene": 0, "segment": 0, "text": "the mug"}).status_code == 200
        assert interaction.learner.wait(120)
    corpus = load_interactions(tmp_path / "log_rgbd")
    assert corpus.scene_of(corpus.examples[0]).depth_image is not None
    interaction.learner.stop()


@pytest.fixture()
def synthetic_scene_dir(tmp_path: Path) -> Path:
    """Two generated scenes as a folder of RGB-D frames: color/, depth/, intrinsics.json."""
    from lsp_torch.synthetic.corpus import GeneratorSettings, generate_corpus

    root = generate_corpus(GeneratorSettings(scenes=2), tmp_path / "gen", workers=1, progress=False)
    frames = tmp_path / "frames"
    (frames / "color").mkdir(parents=True)
    (frames / "depth").mkdir()
    scenes = json.loads((root / "scenes.json").read_text())["scenes"]
    for sid in scenes:
        (frames / "color" / f"f{sid}.png").write_bytes((root / "stimuli_clean" / f"{sid}.png").read_bytes())
        (frames / "depth" / f"f{sid}.png").write_bytes((root / "depth" / f"{sid}.png").read_bytes())
    camera = {k: scenes["1"]["camera"][k] for k in ("fx", "fy", "cx", "cy")}
    (frames / "intrinsics.json").write_text(json.dumps({**camera, "user_depth": scenes["1"]["user_depth"]}))
    return frames


def test_starting_from_a_trained_run(tmp_path: Path, small_corpus: Path) -> None:
    from lsp_torch.experiment import train

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("train", overrides=["data=gre3d3", f"data.root={small_corpus}", "trainer=fast", "folds=2",
                                          "fold_subset=[0]", "n_jobs=1", "logger=none",
                                          f"paths.cache_dir={tmp_path / 'cache'}"])  # fmt: skip
    train(cfg, tmp_path / "run")
    interaction = build_interaction(interact_cfg(tmp_path, "data=gre3d3", f"data.root={small_corpus}",
                                                 f"run_dir={tmp_path / 'run'}", "fold=0"))  # fmt: skip
    assert len(interaction.learner.texts) > 10 and interaction.learner.model.grounding.categories
    with TestClient(create_app(interaction)) as c:
        d = c.post("/api/describe", json={"scene": 0, "segment": 0})
        assert d.status_code == 200 and d.json()["reply"]
    interaction.learner.stop()


def test_evaluate_py_reads_an_interaction_log(client, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    import subprocess
    import sys

    c, _ = client
    for k in range(3):
        c.post("/api/train", json={"scene": k, "segment": 1, "text": "the box"})
    out = tmp_path / "perception.json"
    cmd = [sys.executable, "evaluate.py", "task=perception", "data=interactions", f"data.root={tmp_path / 'log'}",
           f"report_path={out}", f"paths.cache_dir={tmp_path / 'cache'}"]
    run = subprocess.run(cmd, cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    report = json.loads(out.read_text())
    assert report["corpus"]["examples"] == 3 and report["segmentation"]["pointing_agreement"] == 1.0
