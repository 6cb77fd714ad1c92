import cv2
import numpy as np
import pytest

from lsp_torch.perception.boxes import box_containing, iou, match_boxes
from lsp_torch.perception.features import CAT_BLOCKS, REL3D_NAMES, REL_NAMES, scene_features
from lsp_torch.perception.scene import Perceiver
from lsp_torch.perception.segmentation import Segment, SegmentationParams, filter_boxes, segment_rgb


@pytest.mark.parametrize("scene_id", ["14", "9", "2"])  # same-coloured cubes touching; a stack; an occluded cube
def test_segmentation_of_gre3d3_image_matches_annotation(gre3d3, scene_id):
    scene = gre3d3.scenes[scene_id]
    segs = segment_rgb(cv2.imread(str(scene.clean_image)))
    gt = [o.bbox for o in scene.objects]
    matched = match_boxes(gt, [s.box for s in segs], 0.5)
    assert len(segs) == len(gt) and len(matched) == len(gt)
    assert min(iou(gt[i], segs[j].box) for i, j in matched.items()) > 0.8


@pytest.mark.parametrize("scene_id", ["01f-t1n", "05f-t2r", "08f-t1r"])
def test_segmentation_of_stars2_pictures_matches_annotation(shared, scene_id):
    """Grey cubes, balls and cones on a white page: the background is the page, not "unsaturated"."""
    from lsp_torch.data import load_corpus

    scene = load_corpus(shared / "data" / "stars2").scenes[scene_id]
    segs = segment_rgb(cv2.imread(str(scene.clean_image)))
    gt = [o.bbox for o in scene.objects]
    matched = match_boxes(gt, [s.box for s in segs], 0.5)
    assert len(gt) >= 14 and len(segs) == len(gt) and len(matched) == len(gt)
    assert min(iou(gt[i], segs[j].box) for i, j in matched.items()) > 0.8


def _grey_picture() -> np.ndarray:
    """A white page in a thin grey frame: a three-faced grey cube, a shaded grey disc touching nothing, a light
    grey triangle, and a dark line crossing the page."""
    img = np.full((240, 320, 3), 255, np.uint8)
    cv2.rectangle(img, (0, 0), (319, 239), (200, 200, 200), 1)
    cv2.fillConvexPoly(img, np.array([[30, 80], [90, 80], [90, 150], [30, 150]]), (200, 200, 200))
    cv2.fillConvexPoly(img, np.array([[30, 80], [50, 60], [110, 60], [90, 80]]), (170, 170, 170))
    cv2.fillConvexPoly(img, np.array([[90, 80], [110, 60], [110, 130], [90, 150]]), (120, 120, 120))
    for r in range(30, 0, -1):  # shading that no colour step separates
        g = int(110 + 3 * r)
        cv2.circle(img, (170, 110), r, (g, g, g), -1)
    cv2.fillConvexPoly(img, np.array([[230, 150], [290, 150], [260, 70]]), (225, 225, 225))
    cv2.line(img, (0, 200), (319, 200), (60, 60, 60), 1)
    return img


def test_grey_objects_on_white_are_found_and_lines_are_not():
    segs = segment_rgb(_grey_picture())
    want = [(30, 60, 81, 91), (140, 80, 61, 61), (230, 70, 61, 81)]
    assert len(segs) == 3
    assert all(iou(w, s.box) > 0.85 for w, s in zip(want, segs, strict=True)), [s.box for s in segs]


def _cube(img: np.ndarray, x: int, y: int, s: int, colour: tuple[int, int, int]) -> np.ndarray:
    """A GRE3D3-like cube drawn at (x, y): front face, lighter top, darker side, dark outlines; its mask."""
    d, c = s // 3, np.array(colour, float)
    front = np.array([[x, y + d], [x + s, y + d], [x + s, y + d + s], [x, y + d + s]])
    top = np.array([[x, y + d], [x + d, y], [x + s + d, y], [x + s, y + d]])
    side = np.array([[x + s, y + d], [x + s + d, y], [x + s + d, y + s], [x + s, y + d + s]])
    mask = np.zeros(img.shape[:2], np.uint8)
    for poly, shade in ((front, 1.0), (top, 1.25), (side, 0.7)):
        cv2.fillConvexPoly(img, poly, tuple(int(v) for v in np.clip(c * shade, 0, 255)))
        cv2.polylines(img, [poly], True, (20, 20, 20), 1)
        cv2.fillConvexPoly(mask, poly, 1)
    return mask.astype(bool)


def _ball(img: np.ndarray, cx: int, cy: int, r: int, colour: tuple[int, int, int]) -> np.ndarray:
    """A shaded ball with a dark outline; its mask."""
    for k in range(r, 0, -1):
        shade = 0.75 + 0.35 * (1 - k / r)
        cv2.circle(img, (cx, cy), k, tuple(int(v) for v in np.clip(np.array(colour) * shade, 0, 255)), -1)
    cv2.circle(img, (cx, cy), r, (20, 20, 20), 1)
    mask = np.zeros(img.shape[:2], np.uint8)
    cv2.circle(mask, (cx, cy), r, 1, -1)
    return mask.astype(bool)


def _grey_cube(img: np.ndarray, x: int, y: int, s: int) -> np.ndarray:
    """A Stars2-like grey cube: three flat faces of different greys, no outlines; its mask."""
    d = s // 3
    front = np.array([[x, y + d], [x + s, y + d], [x + s, y + d + s], [x, y + d + s]])
    top = np.array([[x, y + d], [x + d, y], [x + s + d, y], [x + s, y + d]])
    side = np.array([[x + s, y + d], [x + s + d, y], [x + s + d, y + s], [x + s, y + d + s]])
    mask = np.zeros(img.shape[:2], np.uint8)
    for poly, g in ((front, 190), (top, 215), (side, 140)):
        cv2.fillConvexPoly(img, poly, (g, g, g), lineType=cv2.LINE_AA)
        cv2.fillConvexPoly(mask, poly, 1)
    return mask.astype(bool)


def _grey_ball(img: np.ndarray, cx: int, cy: int, r: int) -> np.ndarray:
    """A Stars2-like grey ball: smooth diffuse shading lit from the top left (greys 90-240, so along part of
    its rim it matches a cube face's grey), no outline; its mask."""
    yy, xx = np.mgrid[: img.shape[0], : img.shape[1]]
    dx, dy = (xx - cx) / r, (yy - cy) / r
    inside = dx**2 + dy**2 <= 1
    light = np.array([-0.5, -0.5, 0.7]) / np.linalg.norm([-0.5, -0.5, 0.7])
    cos = dx * light[0] + dy * light[1] + np.sqrt(np.clip(1 - dx**2 - dy**2, 0, 1)) * light[2]
    img[inside] = (90 + 150 * (0.5 + 0.5 * cos[inside]))[:, None].astype(np.uint8)
    return inside


def _grey_cone_before_ball(k: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A Stars2-like grey cone (grey constant along lines through its apex, lit from the left) in front of a
    shaded grey ball on white, drawn at ``k`` times the size and shrunk (anti-aliased rims, as a renderer's);
    the picture and the two visible masks."""
    h, w = 240 * k, 320 * k
    img = np.full((h, w), 255.0)
    yy, xx = np.mgrid[:h, :w]
    cx, cy, r = 190 * k, 140 * k, 32 * k
    dx, dy = (xx - cx) / r, (yy - cy) / r
    ball = dx**2 + dy**2 <= 1
    light = np.array([-0.5, -0.5, 0.7]) / np.linalg.norm([-0.5, -0.5, 0.7])
    cos = dx * light[0] + dy * light[1] + np.sqrt(np.clip(1 - dx**2 - dy**2, 0, 1)) * light[2]
    img[ball] = (90 + 150 * (0.5 + 0.5 * cos))[ball]
    ax, ay, base, half = 150 * k, 70 * k, 180 * k, 45 * k
    cone = np.zeros((h, w), np.uint8)
    cv2.fillConvexPoly(cone, np.array([[ax, ay], [ax - half, base], [ax + half, base]]), 1)
    cv2.ellipse(cone, (ax, base), (half, half // 4), 0, 0, 180, 1, -1)
    cone = cone.astype(bool)
    t = np.clip((xx - ax) / np.maximum((yy - ay) * half / (base - ay), 1), -1, 1)
    img[cone] = (235 - 100 * (t + 1) / 2)[cone]

    def small(a: np.ndarray) -> np.ndarray:
        return cv2.resize(a.astype(np.float32), (320, 240), interpolation=cv2.INTER_AREA)

    picture = np.repeat(np.clip(small(img), 0, 255).round().astype(np.uint8)[..., None], 3, axis=2)
    return picture, small(ball & ~cone) > 0.5, small(cone) > 0.5


CASES = ["ball on a cube of its colour", "ball half behind a cube", "grey ball half behind a grey cube on white",
         "grey cone in front of a grey ball on white"]


@pytest.mark.parametrize("case", CASES)
def test_hand_drawn_balls_on_and_behind_cubes_are_their_own_segments(case: str) -> None:
    """Outlines part a ball from the cube of its colour it sits on, and a half-hidden ball's visible part from
    the cube in front of it; without outlines (Stars2's style) the cube's flat faces part it from the ball's
    shading, and the seam's edges and the silhouette's junctions part a cone from the ball behind it: two
    segments, IoU >= 0.8 with each visible mask."""
    img = np.full((240, 320, 3), 150, np.uint8)
    if case == CASES[0]:
        masks = [_cube(img, 120, 110, 70, (40, 170, 40)), _ball(img, 165, 95, 22, (40, 170, 40))]
    elif case == CASES[1]:
        masks = [_ball(img, 212, 150, 28, (40, 40, 200)), _cube(img, 110, 100, 80, (200, 60, 30))]
    elif case == CASES[2]:
        img[:] = 255
        masks = [_grey_ball(img, 205, 150, 30), _grey_cube(img, 110, 100, 80)]
    else:
        img, *masks = _grey_cone_before_ball()
    masks[0] &= ~masks[1]
    segs = segment_rgb(img)
    assert len(segs) == 2
    for m in masks:
        assert max(float((s.mask & m).sum() / (s.mask | m).sum()) for s in segs) >= 0.8
    if case == CASES[3]:  # the rim's anti-aliased pixels at the two junctions joined them before
        assert len(segment_rgb(img, SegmentationParams(junction_share=1.0))) == 1


def _white_ball_on_white_table() -> tuple[np.ndarray, np.ndarray]:
    """A white ball lit from the top left on a white table lit a little more towards the camera, with sensor
    noise (sigma 3 grey levels): along part of the ball the shading passes through the table's grey with no
    step; the picture and the ball's mask."""
    h, w = 240, 320
    yy, xx = np.mgrid[:h, :w]
    img = 215 + 10 * yy / h
    dx, dy = (xx - 160) / 30, (yy - 120) / 30
    ball = dx**2 + dy**2 <= 1
    light = np.array([-0.4, -0.6, 0.7]) / np.linalg.norm([-0.4, -0.6, 0.7])
    cos = dx * light[0] + dy * light[1] + np.sqrt(np.clip(1 - dx**2 - dy**2, 0, 1)) * light[2]
    img[ball] = (60 + 180 * np.clip(cos, 0, 1))[ball]
    img = img + np.random.default_rng(0).normal(0, 3, img.shape)
    return np.repeat(np.clip(img, 0, 255).round().astype(np.uint8)[..., None], 3, axis=2), ball


def test_a_white_ball_on_a_white_table_is_found_whole() -> None:
    """Region growing alone follows the ball's shading into the table and leaves only its dark side; the
    table's smooth fit keeps the lit side out of the background."""
    img, ball = _white_ball_on_white_table()
    assert 200 < int((ball & (np.abs(img[..., 0].astype(float) - 220) < 8)).sum())  # ball pixels of the table's grey

    def ious(params: SegmentationParams) -> list[float]:
        return [float((s.mask & ball).sum() / (s.mask | ball).sum()) for s in segment_rgb(img, params)]

    assert len(ious(SegmentationParams())) == 1 and ious(SegmentationParams())[0] >= 0.9
    assert max(ious(SegmentationParams(background_tolerance=0.0)), default=0.0) < 0.5


@pytest.mark.parametrize("amplitude, radius", [(20, 80), (40, 30)])
def test_a_pool_of_light_on_the_floor_is_not_an_object(amplitude: int, radius: int) -> None:
    """A spotlight on a grey floor is no quadratic: the fit leaves it out, but it touches no object, so it stays
    background and the red ball is the only segment."""
    yy, xx = np.mgrid[:240, :320]
    floor = 140 + amplitude * np.exp(-((xx - 100) ** 2 + (yy - 150) ** 2) / (2 * radius**2))
    noisy = floor + np.random.default_rng(0).normal(0, 2, floor.shape)
    img = np.repeat(np.clip(noisy, 0, 255).astype(np.uint8)[..., None], 3, axis=2)
    cv2.circle(img, (230, 100), 25, (30, 30, 200), -1)
    segs = segment_rgb(img)
    assert [s.box for s in segs] == [(205, 75, 51, 51)]
    loose = segment_rgb(img, SegmentationParams(background_seed=0))
    assert len(loose) > 1  # every part of the picture counts as an object's: the pool comes out


def test_a_floor_no_quadratic_describes_is_left_as_grown() -> None:
    """Light and dark stripes across the floor: most of it strays from any quadratic, so the fit is no model of
    it and nothing leaves the background (the stripes beside the ball came out as two segments)."""
    xx = np.mgrid[:240, :320][1]
    floor = 140 + 15 * np.sin(xx / 25.0) + np.random.default_rng(0).normal(0, 2, xx.shape)
    img = np.repeat(np.clip(floor, 0, 255).astype(np.uint8)[..., None], 3, axis=2)
    cv2.circle(img, (160, 120), 25, (30, 30, 200), -1)
    assert [s.box for s in segment_rgb(img)] == [(135, 95, 51, 51)]


def _box_with_a_table_white_top() -> tuple[np.ndarray, tuple[int, int, int, int]]:
    """A white box on a white table, with sensor noise: its front and side faces shaded, its top the table's
    grey; the picture and the box's box."""
    img = np.full((240, 320), 220, np.uint8)
    x, y, s, d = 120, 90, 70, 23
    front = np.array([[x, y + d], [x + s, y + d], [x + s, y + d + s], [x, y + d + s]])
    top = np.array([[x, y + d], [x + d, y], [x + s + d, y], [x + s, y + d]])
    side = np.array([[x + s, y + d], [x + s + d, y], [x + s + d, y + s], [x + s, y + d + s]])
    for poly, g in ((front, 185), (top, 220), (side, 150)):
        cv2.fillConvexPoly(img, poly, g, lineType=cv2.LINE_AA)
    noisy = img + np.random.default_rng(0).normal(0, 3, img.shape)
    picture = np.repeat(np.clip(noisy, 0, 255).round().astype(np.uint8)[..., None], 3, axis=2)
    return picture, (x, y, s + d + 1, s + d + 1)


def test_two_faces_of_a_box_whose_top_is_the_tables_white_are_one_segment() -> None:
    """The hull of the two faces holds the unseen top, so the cover rule alone keeps them apart; the long
    straight seam between them makes them one box."""
    img, box = _box_with_a_table_white_top()
    segs = segment_rgb(img)
    assert len(segs) == 1 and iou(box, segs[0].box) >= 0.9, [s.box for s in segs]
    assert len(segment_rgb(img, SegmentationParams(contact=0.0))) == 2


def test_each_pixels_largest_neighbour_step_matches_a_direct_count() -> None:
    """The shared neighbour steps that flat faces read: each pixel's largest squared Lab step to one of its four
    neighbours, none beyond the picture's edge."""
    from lsp_torch.perception.segmentation import _Steps

    lab = np.random.default_rng(0).uniform(0, 255, (7, 9, 3)).astype(np.float32)
    h, w = lab.shape[:2]
    want = np.zeros((h, w), np.float32)
    for y in range(h):
        for x in range(w):
            for ny, nx in ((y - 1, x), (y + 1, x), (y, x - 1), (y, x + 1)):
                if 0 <= ny < h and 0 <= nx < w:
                    want[y, x] = max(want[y, x], float(((lab[y, x] - lab[ny, nx]) ** 2).sum()))
    np.testing.assert_allclose(_Steps.of(lab).largest(), want, rtol=1e-5)


def test_filters_drop_thin_boxes_and_specks():
    m = np.zeros((50, 200), bool)
    thin = Segment((0, 0, 110, 10), m)  # 1:11
    ok = Segment((0, 0, 90, 10), None)
    speck = Segment((0, 0, 5, 5), None)
    assert filter_boxes([thin, ok, speck], min_area=50, max_aspect=10) == [ok]


def test_pointing_picks_box_holding_tip_else_nearest():
    boxes = [(0, 0, 10, 10), (20, 0, 10, 10), (2, 2, 4, 4)]
    assert box_containing((3, 3), boxes) == 2  # the smaller of two boxes holding it
    assert box_containing((15, 5), boxes) in (0, 1)
    assert box_containing((29, 30), boxes) == 1


def test_scene_features_shapes_and_blocks(gre3d3):
    scene = gre3d3.scenes["1"]
    img = cv2.imread(str(scene.clean_image))
    segs = segment_rgb(img)
    f = scene_features(img, segs)
    assert f.cat.shape[0] == 3 and f.rel.shape == (3, 3, len(REL_NAMES) + len(REL3D_NAMES))
    assert not f.rel[..., len(REL_NAMES) :].any() and not f.block("shape3d").any()  # no depth, no 3D terms
    assert set(f.cat_blocks) == set(CAT_BLOCKS)
    hist = f.block("color")
    assert torch_allclose(hist.sum(1), 1.0)
    assert float(f.rel[0, 0].abs().sum()) == 0.0
    # The ball (o1) sits on the right cube (o2): contact-on-top holds that way round, not the other.
    matched = match_boxes([o.bbox for o in scene.objects], [s.box for s in segs])
    ball, cube = matched[1], matched[2]
    k = REL_NAMES.index("contact_on_top")
    assert f.rel[ball, cube, k] > 0.5
    assert f.rel[ball, cube, k] > f.rel[cube, ball, k]


def torch_allclose(t, v):  # type: ignore[no-untyped-def]
    return bool(((t - v).abs() < 1e-5).all())


def test_perceiver_cache_round_trip(gre3d3, tmp_path):
    scene = gre3d3.scenes["3"]
    a = Perceiver(cache_dir=tmp_path)(scene)
    assert list((tmp_path / "perception").glob("*.pt"))
    b = Perceiver(cache_dir=tmp_path)(scene)
    assert [s.box for s in a.segments] == [s.box for s in b.segments]
    assert (a.features.cat == b.features.cat).all()
    assert all((x.mask == y.mask).all() for x, y in zip(a.segments, b.segments, strict=True))
    assert a.pointed == a.segment_of(scene.target)


def test_oracle_mode_uses_annotated_boxes(gre3d3):
    scene = gre3d3.scenes["5"]
    p = Perceiver(mode="oracle")(scene)
    assert [s.box for s in p.segments] == [o.bbox for o in scene.objects]
    assert p.object_segment == {o.id: i for i, o in enumerate(scene.objects)}
    for seg in p.segments:  # the object's own pixels, inside its annotated box
        x, y, w, h = seg.box
        assert seg.mask is not None and not seg.mask[:, : max(x - 1, 0)].any()
        assert 0.4 * w * h < seg.mask.sum() <= w * h


@pytest.mark.parametrize("scene_id", ["8", "18", "1", "7"])  # balls in front of / on top of a cube
def test_a_ball_on_or_in_front_of_a_cube_of_its_colour_stays_apart(gre3d3, scene_id):
    """GRE3D3 recoloured: the grey foreground must not take coloured objects' grey rims, which joined balls 8
    and 18 to their cubes in a first version."""
    from lsp_torch.synthetic.same_colour import RELATIONS, recolour

    scene = gre3d3.scenes[scene_id]
    by_id = {o.id: o for o in scene.objects}
    (a, _, b), = [r for r in scene.relations if r[1] in RELATIONS]
    image = recolour(cv2.imread(str(scene.clean_image)), list(by_id[a].bbox), list(by_id[b].bbox))
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV)

    def hue(obj, minus=None):  # median hue of an object's colour pixels (outside ``minus``'s box)
        x, y, w, h = obj.bbox
        inside = np.zeros(hsv.shape[:2], bool)
        inside[y : y + h, x : x + w] = True
        if minus is not None:
            mx, my, mw, mh = minus.bbox
            inside[my : my + mh, mx : mx + mw] = False
        return int(np.median(hsv[..., 0][inside & (hsv[..., 1] > 80) & (hsv[..., 2] > 40)]))

    assert abs(hue(by_id[a]) - hue(by_id[b], minus=by_id[a])) <= 2  # one colour now
    segs = segment_rgb(image)
    gt = [o.bbox for o in scene.objects]
    assert len(segs) == 3 and len(match_boxes(gt, [s.box for s in segs], 0.5)) == 3


def test_same_colour_corpus_recolours_the_front_and_top_objects(gre3d3_root, tmp_path):
    from lsp_torch.data import load_corpus
    from lsp_torch.synthetic.same_colour import same_colour_corpus

    counts = same_colour_corpus(gre3d3_root, tmp_path)
    original, recoloured = load_corpus(gre3d3_root), load_corpus(tmp_path)
    assert counts == {"scenes": 20, "recoloured": 16}  # scenes 4, 9, 14 and 19 were same-coloured already
    assert len(recoloured.examples) == len(original.examples)
    for scene in recoloured.scenes.values():
        colour = {o.id: o.color for o in scene.objects}
        (a, _, b), = [r for r in scene.relations if r[1] in ("on-top-of", "in-front-of")]
        assert colour[a] == colour[b]
        assert scene.clean_image.is_file() and scene.image.is_file()


def test_mask_contact_terms_tell_resting_on_from_boxes_that_overlap() -> None:
    """A ball resting on a cube touches it with its lower outline; a ball beside the cube whose box overlaps
    the cube's box does not touch it at all. Off (the default), the relation features are as before."""
    import torch

    from lsp_torch.perception.features import MASK_REL_NAMES, FeatureParams

    image = np.full((120, 160, 3), 200, np.uint8)
    cube = np.zeros((120, 160), bool)
    cube[60:100, 40:80] = True
    on = np.zeros_like(cube)
    cv2.circle(on.view(np.uint8), (60, 48), 11, 1, -1)  # bottom at row 59: resting on the cube's top
    beside = np.zeros_like(cube)
    cv2.circle(beside.view(np.uint8), (95, 55), 11, 1, -1)  # its box reaches into the cube's box's rows
    segments = [Segment(_box(m), m) for m in (cube, on, beside)]
    plain = scene_features(image, segments)
    rel = scene_features(image, segments, FeatureParams(mask_relations=True)).rel
    assert plain.rel.shape[2] == len(REL_NAMES) + len(REL3D_NAMES)
    assert rel.shape[2] == plain.rel.shape[2] + len(MASK_REL_NAMES)
    assert torch.equal(rel[:, :, : plain.rel.shape[2]], plain.rel)
    rests, touches = rel[:, :, -2], rel[:, :, -1]
    assert rests[1, 0] > 0.4 and touches[1, 0] > 0.1  # the ball on the cube: its lowest pixels lie on it
    assert rests[2, 0] == 0 and touches[2, 0] == 0  # the ball beside it
    assert rests[0, 1] == 0  # the cube does not rest on the ball
    assert torch.all(rel[range(3), range(3)] == 0)

def test_proximity_terms_mark_touching_neighbours_and_each_ones_nearest() -> None:
    """A row of two touching cubes and a third far off, a ball under the row: the touching pair is adjacent
    (1) and each other's nearest; the far cube's nearest is the second cube, which does not return the choice.
    Off (the default), the relation features are as before."""
    import torch

    from lsp_torch.perception.features import PROXIMITY_REL_NAMES, FeatureParams

    image = np.full((120, 200, 3), 200, np.uint8)
    boxes = [(10, 10, 30, 30), (40, 10, 30, 30), (150, 10, 30, 30), (10, 90, 20, 20)]
    segments = []
    for x, y, w, h in boxes:
        m = np.zeros((120, 200), bool)
        m[y : y + h, x : x + w] = True
        segments.append(Segment((x, y, w, h), m))
    plain = scene_features(image, segments)
    rel = scene_features(image, segments, FeatureParams(proximity_relations=True)).rel
    assert rel.shape[2] == plain.rel.shape[2] + len(PROXIMITY_REL_NAMES)
    assert torch.equal(rel[:, :, : plain.rel.shape[2]], plain.rel)
    adjacency, nearest_of_first, nearest_of_second = (rel[:, :, -3 + k] for k in range(3))
    assert adjacency[0, 1] == adjacency[1, 0] == 1.0  # touching
    assert adjacency[1, 2] < 0.1 and adjacency[0, 2] < adjacency[1, 2]  # 80 px off, then 110
    assert 0.1 < adjacency[3, 0] < 0.6  # 50 px below the first cube, sides 20 and 30
    assert nearest_of_first[0, 1] == nearest_of_first[1, 0] == nearest_of_first[2, 1] == 1
    assert nearest_of_first[1, 2] == 0 and nearest_of_first[:, 3].sum() == 0
    assert torch.equal(nearest_of_second, nearest_of_first.T)
    assert torch.all(rel[range(4), range(4)] == 0)



def _box(mask: np.ndarray) -> tuple[int, int, int, int]:
    ys, xs = np.nonzero(mask)
    return int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)


def test_occluded_copy_hides_half_of_an_object_behind_its_neighbour(shared, tmp_path):
    """``python -m lsp_torch.synthetic.occluded``: objects slid behind a neighbour keep 30-90% of their pixels,
    their boxes become what is visible, and the copy reads back as a corpus."""
    from lsp_torch.data import load_corpus
    from lsp_torch.synthetic.occluded import occluded_corpus

    source = shared / "data" / "stars2"
    counts = occluded_corpus(source, tmp_path / "occ")
    corpus, before = load_corpus(tmp_path / "occ"), load_corpus(source)
    assert counts["scenes"] == len(before.scenes) and counts["moved"] >= 100
    moved = 0
    for sid, scene in corpus.scenes.items():
        for o, b in zip(scene.objects, before.scenes[sid].objects, strict=True):
            share = o.extra.get("visible_share", 1.0)
            if share < 1.0:
                moved += 1
                assert 0.3 <= share <= 0.9 and o.bbox[0] < b.bbox[0]  # slid left, behind its neighbour
            else:
                assert o.bbox == b.bbox
    assert moved == counts["moved"]
    # What the copy is for (README): in this picture a ball stands behind a cube, cones and balls behind cones
    # and balls. All 15 objects get a segment only with flat faces, edges inside the shaded grey foreground and
    # the seam rule together; without any one of them some hidden objects join the ones in front.
    scene = corpus.scenes["02f-t1n"]
    image = cv2.imread(str(scene.clean_image))
    found = {}
    for name, change in {"all": {}, "no flat faces": {"flat_step": 0.0}, "no edges": {"canny_high": 0},
                         "no seams": {"seam_step": 0.0}}.items():  # fmt: skip
        segs = segment_rgb(image, SegmentationParams(**change))
        found[name] = len(match_boxes([o.bbox for o in scene.objects], [s.box for s in segs], 0.5))
    assert found["all"] == len(scene.objects) == 15, found
    assert max(found["no flat faces"], found["no edges"], found["no seams"]) < 15, found
    # In 08f-t1n some faces fade into the shading beside them along a seam: only their width keeps them faces.
    scene = corpus.scenes["08f-t1n"]
    image = cv2.imread(str(scene.clean_image))
    gt = [o.bbox for o in scene.objects]
    assert len(match_boxes(gt, [s.box for s in segment_rgb(image)], 0.5)) == len(gt) == 15
    assert len(match_boxes(gt, [s.box for s in segment_rgb(image, SegmentationParams(band_width=1e9))], 0.5)) < 15
    # In 04f-t1r seams meet the outline where no edge is looked for (the rim): there the concave turns of the
    # grey silhouette keep the rim from linking objects (13 of 15 without), while the grey cone standing
    # before the red cube keeps its two lit halves linked at its base (a red neighbour makes no junction).
    scene = corpus.scenes["04f-t1r"]
    image = cv2.imread(str(scene.clean_image))
    gt = [o.bbox for o in scene.objects]
    assert len(match_boxes(gt, [s.box for s in segment_rgb(image)], 0.5)) == len(gt) == 15
    assert len(match_boxes(gt, [s.box for s in segment_rgb(image, SegmentationParams(junction_share=1.0))],
                           0.5)) < 15  # fmt: skip
    # On a noisy picture (a photo, a noisy render) fixed Canny thresholds would find texture: no edges there.
    noisy = np.clip(image + np.random.default_rng(0).normal(0, 3, image.shape), 0, 255).astype(np.uint8)
    boxes = [s.box for s in segment_rgb(noisy)]
    assert boxes == [s.box for s in segment_rgb(noisy, SegmentationParams(canny_high=0))]
    assert boxes != [s.box for s in segment_rgb(noisy, SegmentationParams(edge_noise=1e9))]
