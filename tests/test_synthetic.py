"""The synthetic RGB-D corpus: determinism, the layout on disk, relation geometry, speakers, RGB-D
segmentation and its filters, 3D features, pointing and the 15-frame rule, and ``data=synthetic``."""

from __future__ import annotations

import filecmp
import json
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from lsp_torch.config import PROJECT_ROOT, corpus_from_cfg, data_root, gold_lexicon_path
from lsp_torch.data.corpus import CorpusError, load_corpus
from lsp_torch.data.gold import GoldLexicon, gold_relation
from lsp_torch.evaluation.generation import generation_task
from lsp_torch.evaluation.oracle import oracle_check
from lsp_torch.evaluation.perception_report import perception_report
from lsp_torch.perception.boxes import match_boxes
from lsp_torch.perception.features import REL3D_NAMES, REL_NAMES
from lsp_torch.perception.pointing import pointed_segment
from lsp_torch.perception.rgbd import segment_rgbd
from lsp_torch.perception.scene import Perceiver
from lsp_torch.synthetic.corpus import GeneratorSettings, generate_corpus, generate_scene
from lsp_torch.synthetic.render import RenderSettings, render
from lsp_torch.synthetic.scenes import Layout, PlacedObject, make_pencil, relations
from lsp_torch.synthetic.shapes import object_primitives
from lsp_torch.synthetic.speakers import SPEAKERS, SpeakerProfile, describe

CONF = str(PROJECT_ROOT / "conf")


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory) -> Path:
    """Forty generated scenes (three descriptions each)."""
    return generate_corpus(GeneratorSettings(scenes=40), tmp_path_factory.mktemp("syn") / "corpus", workers=2)


def _obj(oid: str, category: str, x: float, z: float, color: str = "red", support: PlacedObject | None = None,
         size: str = "large") -> PlacedObject:  # fmt: skip
    prims, (hx, h, hz) = object_primitives(category, 1.0 if size == "large" else 0.68)
    y = support.half[1] if support is not None else 0.0
    o = PlacedObject(oid, category, color, size, np.array([x, y, z]), 0.0, prims, (hx, h, hz))
    o.support = support.id if support is not None else None
    return o


def test_same_seed_gives_byte_identical_files_whatever_the_workers(tmp_path: Path) -> None:
    g = GeneratorSettings(scenes=5, seed=3)
    a = generate_corpus(g, tmp_path / "a", workers=1, progress=False)
    b = generate_corpus(g, tmp_path / "b", workers=2, progress=False)
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert len(files) == 4 + 3 * 5  # csv, scenes, tracks, lexicon; 3 images a scene; none left over
    assert {str(f) for f in files} == {str(p.relative_to(b)) for p in b.rglob("*") if p.is_file()}
    _, mismatch, errors = filecmp.cmpfiles(a, b, [str(f) for f in files], shallow=False)
    assert not mismatch and not errors
    c = generate_corpus(replace(g, seed=4), tmp_path / "c", workers=1, progress=False)
    assert (c / "descriptions.csv").read_bytes() != (a / "descriptions.csv").read_bytes()


def test_an_interrupted_generation_resumes_from_the_scenes_written(tmp_path: Path) -> None:
    g = GeneratorSettings(scenes=4)
    full = generate_corpus(g, tmp_path / "full", workers=1, progress=False)
    partial = tmp_path / "resumed.partial"
    generate_corpus(replace(g, scenes=2), tmp_path / "first_two", workers=1, progress=False)
    (partial / "parts").mkdir(parents=True)
    for sid in ("1", "2"):  # scenes 1 and 2 already written when the run stopped
        for folder in ("stimuli", "stimuli_clean", "depth"):
            (partial / folder).mkdir(exist_ok=True)
            (partial / folder / f"{sid}.png").write_bytes((tmp_path / "first_two" / folder / f"{sid}.png").read_bytes())
        scene = generate_scene(g, int(sid) - 1)
        meta = {k: scene[k] for k in ("id", "entry", "rows", "tracks")}
        (partial / "parts" / f"{sid}.json").write_text(json.dumps(meta))
    resumed = generate_corpus(g, tmp_path / "resumed", workers=1, progress=False)
    assert (resumed / "descriptions.csv").read_bytes() == (full / "descriptions.csv").read_bytes()
    assert not partial.exists()


def test_reading_back_what_was_written(synthetic: Path) -> None:
    corpus = load_corpus(synthetic)
    assert len(corpus.scenes) == 40 and len(corpus) == 120 and not corpus.skipped
    assert {e.participant for e in corpus.examples} <= set(SPEAKERS)
    scene = corpus.scenes["7"]
    assert scene.depth_image is not None and scene.depth_image.is_file()
    assert {"fx", "fy", "cx", "cy"} <= set(scene.extra["camera"]) and scene.extra["user_depth"] > 1.0
    ex = corpus.examples[0]
    track = corpus.track(ex)
    assert track is not None and track.elbow.shape == track.hand.shape and track.elbow.shape[1] == 3
    raw = (synthetic / "descriptions.csv").read_bytes()
    assert b"\r" in raw and b"\n" not in raw  # GRE3D3's old Mac line endings
    for o in scene.objects:
        lo, hi = o.extra["box3d"]
        assert all(h > lo_ for lo_, h in zip(lo, hi, strict=True)) and o.type and o.color and o.size
    relational = sum(e.relational for e in corpus.examples) / len(corpus)
    assert 0.15 < relational < 0.7


def test_bad_track_reference_and_depth_without_camera_are_named(synthetic: Path, tmp_path: Path) -> None:
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(synthetic, bad)
    text = (bad / "descriptions.csv").read_bytes().decode("latin-1").replace(",1-0\r", ",nope\r", 1)
    (bad / "descriptions.csv").write_bytes(text.encode("latin-1"))
    corpus = load_corpus(bad)
    with pytest.raises(CorpusError, match=r"row 2: track 'nope'"):
        corpus.track(corpus.examples[0])
    scenes = json.loads((bad / "scenes.json").read_text())
    del scenes["scenes"]["1"]["camera"]
    (bad / "scenes.json").write_text(json.dumps(scenes))
    with pytest.raises(CorpusError, match="no camera"):
        Perceiver()(load_corpus(bad).scenes["1"])


def test_relations_follow_geometry_on_hand_built_scenes() -> None:
    book = _obj("o0", "book", -0.2, 0.3)
    mug = _obj("o1", "mug", -0.2, 0.3, support=book, size="small")
    can = _obj("o2", "can", 0.2, 0.32)
    bowl = _obj("o3", "bowl", 0.2, 0.55)
    near = _obj("o4", "box", 0.03, 0.3)
    rels = set(relations([book, mug, can, bowl, near], next_to=0.09))
    assert ("o1", "on-top-of", "o0") in rels
    assert not any(r[0] == "o1" and r[2] == "o0" and r[1] != "on-top-of" for r in rels)
    assert ("o0", "left-of", "o2") in rels and ("o2", "right-of", "o0") in rels
    assert ("o2", "in-front-of", "o3") in rels and ("o3", "behind", "o2") in rels
    assert ("o4", "next-to", "o0") in rels and ("o0", "next-to", "o4") in rels
    assert ("o0", "next-to", "o2") not in rels  # 0.4 m apart
    assert ("o1", "next-to", "o4") not in rels  # stacked objects are not next to the table's


def test_gold_relations_of_a_3d_scene_come_from_its_list(synthetic: Path) -> None:
    corpus = load_corpus(synthetic)
    scene = next(s for s in corpus.scenes.values() if any(r == "on-top-of" for _, r, _ in s.relations))
    on = gold_relation(scene, "on-top-of")
    below = gold_relation(scene, "below")
    assert on.any() and torch_equal(below, on.T)
    a, _, b = next(t for t in scene.relations if t[1] == "on-top-of")
    assert not gold_relation(scene, "left-of")[scene.object_index(a), scene.object_index(b)]


def torch_equal(a, b) -> bool:  # type: ignore[no-untyped-def]
    return bool((a == b).all())


def test_speakers_use_determiners_relations_and_recognition_errors() -> None:
    rng = np.random.default_rng(0)
    green_book = _obj("o0", "book", -0.2, 0.3, color="green")
    red_book = _obj("o1", "book", 0.2, 0.3, color="red")
    mug = _obj("o2", "mug", -0.2, 0.3, color="orange", support=green_book, size="small")
    objs = [green_book, red_book, mug]
    rels = relations(objs)
    plain = SpeakerProfile("plain", overspecify=0.0, underspecify=0.0, relational=0.0, a_for_unique=0.0)
    assert describe(rng, plain, green_book, objs, rels, 0.0, 0.0).text == "the green book"
    assert describe(rng, plain, mug, objs, rels, 0.0, 0.0).text == "the mug"
    talker = replace(plain, relational=10.0)
    utt = describe(rng, talker, mug, objs, rels, 1.0, 0.0)
    assert utt.text.startswith("the mug ") and "book" in utt.text and "rel" in utt.pattern.split()
    there = replace(plain, frames={"there is {np_a} on the table": 1.0})
    assert describe(rng, there, mug, objs, rels, 0.0, 0.0).text == "there is an orange mug on the table" or \
        describe(rng, there, mug, objs, rels, 0.0, 0.0).text == "there is a mug on the table"  # fmt: skip
    noisy = [describe(rng, plain, green_book, objs, rels, 0.0, 1.0) for _ in range(20)]
    assert all(u.cleaned == "the green book" for u in noisy) and all(u.text != u.cleaned for u in noisy)


def _hand_scene(objects: list[PlacedObject], clutter: list[PlacedObject] | None = None):  # type: ignore[no-untyped-def]
    rs = RenderSettings()
    shot = render(Layout(objects, clutter or []), rs, np.random.default_rng(0))
    return shot, rs.camera()


def test_rgbd_segmentation_filters_thin_boxes_and_segments_behind_the_user() -> None:
    box = _obj("o0", "box", -0.1, 0.3, color="blue")
    far = _obj("o1", "can", 0.15, 0.9, color="green")  # at the far end of the table
    pencil = make_pencil(0.05, 0.12)
    shot, cam = _hand_scene([box, far], [pencil])
    bgr = shot.rgb[:, :, ::-1].copy()
    z_far = float(cam.world_to_camera(far.position)[2])
    segs, _ = segment_rgbd(bgr, shot.depth_mm, cam.intrinsics(), user_depth=z_far + 0.5)
    gt = [_visible_box(shot.instance == i) for i in range(2)]
    assert len(segs) == 2 and len(match_boxes(gt, [s.box for s in segs])) == 2  # the pencil (1:20) is dropped
    segs, _ = segment_rgbd(bgr, shot.depth_mm, cam.intrinsics(), user_depth=z_far - 0.1)
    assert len(segs) == 1 and match_boxes(gt[:1], [s.box for s in segs]) == {0: 0}  # the can is behind the user
    from lsp_torch.perception.rgbd import DepthParams

    loose = DepthParams(max_aspect=40.0)
    segs, _ = segment_rgbd(bgr, shot.depth_mm, cam.intrinsics(), loose, user_depth=z_far + 0.5)
    assert len(segs) == 3  # without the aspect-ratio filter the pencil is a segment


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


@pytest.mark.parametrize(
    "layout, n",
    [
        ("can on a box", 2), ("mug on a book", 2), ("box on a book", 2),  # stacks of one colour
        ("mug on a small box", 2), ("can on a small box", 2),  # the support's top mostly hidden by what stands on it
        ("can beside a box", 2),  # touching in the image, of one colour, the taller one behind
        ("bottle", 1), ("bowl", 1), ("box", 1),  # a neck on a body, a bowl's floor: one object each
        ("ball on a cube", 2), ("cone beside a cube", 2), ("ball", 1), ("cone", 1),  # GRE3D3's and Stars2's shapes
    ],
)  # fmt: skip
def test_same_coloured_objects_are_split_where_one_stands_on_or_beside_another(layout: str, n: int) -> None:
    """RGB-D segmentation of hand-built scenes of one colour: each object one segment, IoU >= 0.8 with its
    rendered mask, and single objects with faces below their top (a bottle's shoulder) stay whole."""
    objects = {
        "can on a box": lambda: [box := _obj("o0", "box", -0.05, 0.35, "red"),
                                 _obj("o1", "can", -0.05, 0.35, "red", support=box, size="small")],
        "mug on a book": lambda: [book := _obj("o0", "book", 0.0, 0.35, "green"),
                                  _obj("o1", "mug", 0.0, 0.35, "green", support=book, size="small")],
        "box on a book": lambda: [book := _obj("o0", "book", 0.0, 0.35, "blue"),
                                  _obj("o1", "box", 0.0, 0.35, "blue", support=book, size="small")],
        "mug on a small box": lambda: [box := _obj("o0", "box", 0.0, 0.45, "orange", size="small"),
                                       _obj("o1", "mug", 0.0, 0.45, "orange", support=box, size="small")],
        "can on a small box": lambda: [box := _obj("o0", "box", -0.1, 0.5, "green", size="small"),
                                       _obj("o1", "can", -0.1, 0.5, "green", support=box, size="small")],
        "can beside a box": lambda: [_obj("o0", "box", -0.03, 0.30, "yellow", size="small"),
                                     _obj("o1", "can", 0.04, 0.36, "yellow")],
        "bottle": lambda: [_obj("o0", "bottle", 0.0, 0.35, "purple")],
        "bowl": lambda: [_obj("o0", "bowl", 0.0, 0.35, "orange")],
        "box": lambda: [_obj("o0", "box", 0.0, 0.35, "orange")],
        "ball on a cube": lambda: [cube := _obj("o0", "cube", 0.0, 0.35, "red"),
                                   _obj("o1", "ball", 0.0, 0.35, "red", support=cube, size="small")],
        "cone beside a cube": lambda: [_obj("o0", "cube", -0.03, 0.32, "blue", size="small"),
                                       _obj("o1", "cone", 0.04, 0.38, "blue")],
        "ball": lambda: [_obj("o0", "ball", 0.0, 0.35, "green")],
        "cone": lambda: [_obj("o0", "cone", 0.0, 0.35, "yellow")],
    }[layout]()
    shot, cam = _hand_scene(objects)
    segs, _ = segment_rgbd(shot.rgb[:, :, ::-1].copy(), shot.depth_mm, cam.intrinsics())
    assert len(segs) == n
    for i in range(n):
        assert max(_iou(s.mask, shot.instance == i) for s in segs) >= 0.8, objects[i].category


def test_balls_and_cones_are_hit_where_their_surfaces_are() -> None:
    """Rays against the sphere and the cone: the distance and normal of the first hit, and misses beside them."""
    from lsp_torch.synthetic.shapes import intersect

    ball, _ = object_primitives("ball", 1.0)
    cone, (r, h, _) = object_primitives("cone", 1.0)
    down = np.array([[0.0, -1.0, 0.0], [0.0, -1.0, 0.0]])
    hit = intersect(ball, np.array([[0.0, 1.0, 0.0], [0.2, 1.0, 0.0]]), down, np.zeros(3), 0.0)
    assert hit.t[0] == pytest.approx(1.0 - 0.10) and np.isinf(hit.t[1])  # the top of a 5 cm ball; a miss
    assert np.allclose(hit.normal[0], (0.0, 1.0, 0.0))
    hit = intersect(cone, np.array([[0.0, 1.0, 0.0]]), down[:1], np.zeros(3), 0.0)
    assert hit.t[0] == pytest.approx(1.0 - h)  # its apex
    side = intersect(cone, np.array([[-1.0, h / 2, 0.0], [-1.0, h + 0.01, 0.0]]), np.array([[1.0, 0.0, 0.0]] * 2),
                     np.zeros(3), 0.0)  # fmt: skip
    assert side.t[0] == pytest.approx(1.0 - r / 2) and np.isinf(side.t[1])  # half way up, half the radius; above it
    assert side.normal[0, 0] < 0 < side.normal[0, 1]  # facing the ray and tilted up


def test_shape_corpora_stack_only_their_own_categories() -> None:
    """``data=synthetic_rgb_gre3d``'s categories are balls and cubes: whatever is stacked is one of them, on a cube."""
    from lsp_torch.synthetic.scenes import SceneSettings, sample_layout

    s = SceneSettings(categories=("ball", "cube"), stack_share=1.0)
    layouts = [sample_layout(np.random.default_rng(i), s).objects for i in range(30)]
    pairs = [(o, {b.id: b for b in objs}[o.support]) for objs in layouts for o in objs if o.support is not None]
    assert {o.category for objs in layouts for o in objs} == {"ball", "cube"} and len(pairs) >= 20
    assert {base.category for _, base in pairs} == {"cube"} and {top.category for top, _ in pairs} == {"ball", "cube"}
    from omegaconf import OmegaConf

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        node = compose("train", overrides=["data=synthetic_rgb_stars2"]).data.generator
    g = replace(GeneratorSettings.from_dict(OmegaConf.to_container(node, resolve=True)), scenes=2)
    scene = generate_scene(g, 0)
    assert scene["depth"] is None and scene["rows"]
    assert {(o["type"], o["color"]) for o in scene["entry"]["objects"]} <= {
        (t, c) for t in ("ball", "cube", "cone") for c in ("grey", "white")}


def _visible_box(mask: np.ndarray) -> tuple[int, int, int, int]:
    ys, xs = np.nonzero(mask)
    return int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)


def test_rgbd_segmentation_finds_the_generated_objects(synthetic: Path) -> None:
    corpus = load_corpus(synthetic)
    report = perception_report(corpus, Perceiver()).as_report()["segmentation"]
    assert report["object_recall"] >= 0.95 and report["object_precision"] >= 0.9
    assert report["pointing_accuracy"] >= 0.93 and report["no_dwell_silent"] in (None, 1.0)


def test_same_colour_stacks_are_drawn_only_when_asked() -> None:
    from lsp_torch.synthetic.scenes import SceneSettings, sample_layout

    def stacks(share: float) -> list[tuple[str, str]]:
        s = SceneSettings(stack_share=1.0, same_colour_stacks=share)
        out = []
        for i in range(40):
            objs = sample_layout(np.random.default_rng(i), s).objects
            by_id = {o.id: o for o in objs}
            out += [(o.color, by_id[o.support].color) for o in objs if o.support is not None]
        return out

    assert len(stacks(0.0)) >= 20 and all(top != base for top, base in stacks(0.0))
    assert len(stacks(1.0)) >= 20 and all(top == base for top, base in stacks(1.0))


def test_biased_speakers_describe_only_the_target_categories() -> None:
    g = GeneratorSettings(scenes=6, target_categories=("mug",))
    plain = GeneratorSettings(scenes=6)
    for i in range(6):
        scene = generate_scene(g, i)
        kinds = {o["id"]: o["type"] for o in scene["entry"]["objects"]}
        assert scene["rows"] and all(kinds[row[6]] == "mug" for row in scene["rows"])
    # off, nothing is drawn differently: the corpora cached before the setting existed keep their name and files
    assert replace(g, target_categories=()).key() == plain.key() != g.key()
    assert generate_scene(plain, 2)["rows"] == generate_scene(replace(g, target_categories=()), 2)["rows"]
    with pytest.raises(ValueError, match=r"target_categories \['ball'\] are not among"):
        GeneratorSettings.from_dict({**_generator_node(), "target_categories": ["ball"]})


def test_the_ball_biased_corpus_names_cubes_only_as_landmarks() -> None:
    """``data=synthetic_biased_balls``: seven balls and cubes a scene, every description of a ball, so "cube" is
    said only in relational descriptions, of the landmark."""
    from omegaconf import OmegaConf

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        node = compose("train", overrides=["data=synthetic_biased_balls"]).data.generator
    g = replace(GeneratorSettings.from_dict(OmegaConf.to_container(node, resolve=True)), scenes=8)
    said_cube = 0
    for i in range(8):
        scene = generate_scene(g, i)
        kinds = {o["id"]: o["type"] for o in scene["entry"]["objects"]}
        assert len(kinds) == 7 and set(kinds.values()) <= {"ball", "cube"}
        for row in scene["rows"]:
            assert kinds[row[6]] == "ball"
            if "cube" in row[3].split() or "box" in row[3].split():
                said_cube += 1
                assert {"rel", "lm_type"} <= set(row[5].split()), row  # the landmark's noun, never the target's
    assert said_cube >= 1


def test_rgb_only_hard_cases_are_written_with_clicks_and_keep_the_default_corpus() -> None:
    """``data=synthetic_rgb*``: no depth image, so no skeleton either: each row's pointing is a click on the
    target; the grey case draws grey and white objects on a white table. Off, the corpus is as before."""
    from omegaconf import OmegaConf

    from lsp_torch.synthetic.scenes import COLORS

    def settings(name: str) -> GeneratorSettings:
        with initialize_config_dir(config_dir=CONF, version_base="1.3"):
            node = compose("train", overrides=[f"data={name}"]).data.generator
        return GeneratorSettings.from_dict(OmegaConf.to_container(node, resolve=True))

    assert settings("synthetic").key() == GeneratorSettings().key() == "3ec95dd3dd55"  # the cached default corpus
    grey = replace(settings("synthetic_rgb_grey"), scenes=4)
    assert not grey.render.depth and grey.key() != settings("synthetic_rgb").key() != GeneratorSettings().key()
    for i in range(4):
        scene = generate_scene(grey, i)
        assert scene["depth"] is None and scene["tracks"] == {}
        rgb = cv2.imdecode(np.frombuffer(scene["rgb"], np.uint8), cv2.IMREAD_COLOR)
        boxes = {o["id"]: o["bbox"] for o in scene["entry"]["objects"]}
        assert {o["color"] for o in scene["entry"]["objects"]} <= {"grey", "white"}
        for row in scene["rows"]:
            assert row[7] == ""  # no track
            x, y = int(row[8]), int(row[9])
            bx, by, bw, bh = boxes[row[6]]
            assert bx <= x < bx + bw and by <= y < by + bh  # the click lands on the target
            b, g, r = (int(v) for v in rgb[y, x])
            assert max(b, g, r) - min(b, g, r) < 30  # a grey or white object, no colour to find it by
    with pytest.raises(ValueError, match=r"scene.colors: unknown colours \['gray'\]"):
        GeneratorSettings.from_dict({**_generator_node(), "scene": {**_generator_node()["scene"], "colors": ["gray"]}})
    assert "grey" in COLORS and "grey" not in GeneratorSettings().scene.colors


def test_an_rgb_only_corpus_is_read_back_with_clicks_as_pointing(tmp_path: Path) -> None:
    plain = GeneratorSettings(scenes=3)
    g = replace(plain, render=replace(plain.render, depth=False))
    root = generate_corpus(g, tmp_path / "rgb", workers=1, progress=False)
    assert not (root / "depth").exists()
    corpus = load_corpus(root)
    perceiver = Perceiver(cache_dir=None)
    hits = 0
    for ex in corpus.examples:
        scene = corpus.scene_of(ex)
        assert ex.track == "" and ex.point is not None and scene.depth_image is None
        p = perceiver(scene)
        hits += p.pointed_by(corpus.track(ex), ex.point) == p.segment_of(ex.target)
    assert hits >= 0.7 * len(corpus.examples)  # the RGB segmenter on these renders: see README, issue 14


def _generator_node() -> dict:
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.load(PROJECT_ROOT / "conf" / "data" / "synthetic.yaml").generator)


def test_rgbd_scenes_get_3d_relation_features(synthetic: Path) -> None:
    corpus = load_corpus(synthetic)
    scene = next(s for s in corpus.scenes.values() if any(r == "on-top-of" for _, r, _ in s.relations))
    p = Perceiver()(scene)
    a, _, b = next(t for t in scene.relations if t[1] == "on-top-of")
    i, j = p.segment_of(a), p.segment_of(b)
    assert i is not None and j is not None
    rel = p.features.rel
    assert rel.shape[2] == len(REL_NAMES) + len(REL3D_NAMES)
    support = len(REL_NAMES) + REL3D_NAMES.index("support_3d")
    height = len(REL_NAMES) + REL3D_NAMES.index("height_difference_3d")
    assert rel[i, j, support] > 0.3 and rel[j, i, support] < 0.05 and rel[i, j, height] > 0.02
    assert p.features.block("shape3d").abs().sum() > 0


def test_the_15_frame_rule() -> None:
    lo, hi = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]]), np.array([[0.1, 0.1, 0.1], [0.4, 0.1, 0.1]])
    elbow_at = lambda x: np.array([x, 0.5, 0.45])  # noqa: E731
    hand_at = lambda x: np.array([x, 0.4, 0.35])  # noqa: E731  (straight down towards the box at x)

    def track(xs: list[float]) -> tuple[np.ndarray, np.ndarray]:
        return np.array([elbow_at(x) for x in xs]), np.array([hand_at(x) for x in xs])

    away = [2.0] * 5
    assert pointed_segment(*track(away + [0.05] * 16 + away), lo, hi, smoothing=1) == 0
    assert pointed_segment(*track(away + [0.05] * 15 + away), lo, hi, smoothing=1) is None  # 15 is not more
    broken = [0.05] * 10 + [2.0] + [0.05] * 10
    assert pointed_segment(*track(broken), lo, hi, smoothing=1) is None
    switching = [0.05] * 10 + [0.35] * 20
    assert pointed_segment(*track(switching), lo, hi, smoothing=1) == 1


def test_oracle_checks_on_a_generated_corpus(synthetic: Path) -> None:
    corpus = load_corpus(synthetic)
    r = oracle_check(corpus, GoldLexicon.load(synthetic / "gold_lexicon.json"))
    assert r.parse_coverage >= 0.98 and r.accuracy >= 0.9


def test_data_synthetic_generates_on_first_use_and_reuses_the_cache(tmp_path: Path) -> None:
    overrides = ["data=synthetic", "data.generator.scenes=3", f"paths.cache_dir={tmp_path}"]
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("train", overrides=overrides)
        other = compose("train", overrides=[*overrides, "data.generator.seed=9"])
    root = data_root(cfg)
    assert root.parent == tmp_path / "synthetic" and (root / "scenes.json").is_file()
    stamp = (root / "descriptions.csv").stat().st_mtime_ns
    assert len(corpus_from_cfg(cfg)) == 9 and (root / "descriptions.csv").stat().st_mtime_ns == stamp
    assert gold_lexicon_path(cfg) == root / "gold_lexicon.json"
    assert data_root(other) != root
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        assert compose("train").data.name == "synthetic"  # python train.py with no arguments


def test_generator_settings_come_whole_from_the_config() -> None:
    from omegaconf import OmegaConf

    node = OmegaConf.to_container(OmegaConf.load(PROJECT_ROOT / "conf" / "data" / "synthetic.yaml").generator)
    assert GeneratorSettings.from_dict(node) == GeneratorSettings()  # the dataclass's defaults are conf's
    with pytest.raises(ValueError, match="unknown speakers"):
        GeneratorSettings.from_dict({**node, "speakers": {"nobody": 1.0}})
    with pytest.raises(ValueError, match=r"unknown settings \['scenez'\]"):
        GeneratorSettings.from_dict({**node, "scenez": 3})
    with pytest.raises(ValueError, match=r"generator settings.scene: unknown settings \['colours'\]"):
        GeneratorSettings.from_dict({**node, "scene": {**node["scene"], "colours": ["red"]}})
    with pytest.raises(ValueError, match="GeneratorSettings.asr_error: not in the config"):
        GeneratorSettings.from_dict({k: v for k, v in node.items() if k != "asr_error"})


def test_jobs_asking_for_the_same_corpus_at_once_generate_it_once(tmp_path: Path) -> None:
    from concurrent.futures import ProcessPoolExecutor

    from lsp_torch.synthetic.corpus import ensure_corpus

    g = GeneratorSettings(scenes=3)
    with ProcessPoolExecutor(2) as pool:
        roots = list(pool.map(ensure_corpus, [g, g], [tmp_path, tmp_path], [1, 1]))
    assert roots[0] == roots[1] and len(load_corpus(roots[0])) == 9
    assert not any(p.name.endswith(".partial") for p in (tmp_path / "synthetic").iterdir())


@pytest.mark.slow  # trains two folds and runs the generation task: ~5 minutes
def test_table3_on_a_corpus_with_a_target_per_description(synthetic: Path, tmp_path: Path) -> None:
    """Synthetic scenes have a target per description, not per scene: each described object is generated for
    once, weighted by its descriptions, and judged against the generated annotation."""
    overrides = ["data=synthetic", f"data.root={synthetic}", "folds=2", "n_jobs=1", "trainer.epochs=1",
                 "trainer.eval_every=0", "trainer.progress=false", "logger=none", f"paths.cache_dir={tmp_path}",
                 "task=generation", "task.variants=[lsp_det]", f"run_dir={tmp_path / 'run'}"]  # fmt: skip
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose("evaluate", overrides=overrides)
    report = generation_task(cfg)
    corpus = load_corpus(synthetic)
    described = {(ex.scene_id, ex.target) for ex in corpus.examples}
    rows = [d for d in report["descriptions"] if d["model"] == "lsp_det"]
    assert {(d["scene"], d["target"]) for d in rows} <= described
    # every described object is a model row, those without a segment too (judged a miss on every count)
    assert sum(d["examples"] for d in rows) == len(corpus.examples)
    missed = sum(d["examples"] for d in rows if not d["text"])
    assert missed >= report["examples_without_target_segment"]
    assert len(rows) > len({d["scene"] for d in rows})  # more than one object per scene
    assert report["table3"]["lsp_det"]["nouns"] > 0.0 and report["table3"]["incremental"]["unique"] > 0.9
