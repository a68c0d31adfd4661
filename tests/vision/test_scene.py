"""Synthetic RGB-D frames of the setup (paper Fig. 1b) and their ground truth."""

from pathlib import Path

import numpy as np
import pytest

import experiments
from hand import BarrettHand
from vision import (
    FINGERTIP_COLOUR,
    FINGERTIP_HEIGHT,
    SPONGE_COLOURS,
    Frame,
    KinectCamera,
    PalmView,
    SceneLayout,
    SensorModel,
    contour_moments,
    ellipse,
    fill_contour,
    render_scene,
    rounded_rectangle,
    silhouette,
)

KIMIA = Path(experiments.__file__).parent / "data" / "kimia99"


def test_same_seed_same_frame_other_seed_other_noise():
    obj, tgt = rounded_rectangle(100.0, 60.0, 10.0), ellipse(40.0, 25.0)
    a = render_scene(obj, tgt, seed=3)
    b = render_scene(obj, tgt, seed=3)
    c = render_scene(obj, tgt, seed=4)
    assert np.array_equal(a.rgb, b.rgb)
    assert np.array_equal(a.depth, b.depth, equal_nan=True)
    assert not np.array_equal(a.rgb, c.rgb)
    assert np.array_equal(a.object_mask, c.object_mask)


def test_frame_layout_and_ground_truth():
    cam = KinectCamera()
    obj = rounded_rectangle(100.0, 60.0, 10.0, angle=0.2)
    f = render_scene(
        obj,
        ellipse(40.0, 25.0),
        seed=0,
        layout=SceneLayout(object_depth=620.0, target_depth=760.0),
    )
    assert isinstance(f, Frame)
    assert f.rgb.shape == (480, 640, 3) and f.rgb.dtype == np.uint8
    assert f.depth.shape == (480, 640) and f.depth.dtype == np.float32
    assert np.array_equal(f.object_mask, fill_contour(f.object_px, f.shape))
    assert np.array_equal(f.target_mask, fill_contour(f.target_px, f.shape))
    sx, sy = (int(round(v)) for v in f.object_seed)
    tx, ty = (int(round(v)) for v in f.target_seed)
    assert f.object_mask[sy, sx] and f.target_mask[ty, tx]
    # the object is drawn at its depth: back to the palm frame it is the given contour
    back = cam.pixels_to_palm(f.object_px, 620.0, f.palm_centre_px)
    assert np.allclose(back, obj, atol=1e-9)
    # the target appears smaller by the ratio of depths (eq. (3))
    ratio = contour_moments(f.target_px).area / contour_moments(ellipse(40.0, 25.0)).area
    assert ratio == pytest.approx((cam.focal_px / 760.0) ** 2, rel=2e-3)
    assert np.nanmedian(f.depth[f.object_mask]) == pytest.approx(620.0, abs=1.0)
    assert np.nanmedian(f.depth[f.target_mask]) == pytest.approx(760.0, abs=1.0)
    assert 0.0005 < np.isnan(f.depth).mean() < 0.005


def test_target_is_turned_about_its_centroid():
    tgt = rounded_rectangle(90.0, 40.0, 8.0)
    f = render_scene(
        ellipse(40.0, 30.0),
        tgt,
        seed=1,
        layout=SceneLayout(
            target_rotation=np.radians(30.0), target_centre_px=(500.0, 300.0), target_depth=800.0
        ),
    )
    # in mm on the card's plane (the pixel axes differ by the focal lengths' ratio)
    card = f.camera.pixels_to_palm(f.target_px, 800.0, (500.0, 300.0))
    m = contour_moments(card)
    assert np.degrees(m.angle) == pytest.approx(30.0, abs=1e-4)
    assert np.allclose(m.centroid, 0.0, atol=1e-5)
    assert m.area == pytest.approx(contour_moments(tgt).area, rel=1e-6)


def test_sensor_noise_has_the_requested_sigma():
    f = render_scene(
        ellipse(30.0, 20.0),
        seed=2,
        layout=SceneLayout(clutter=False),
        sensor=SensorModel(light=0.0, blur=0.0, noise_sigma=6.0),
    )
    patch = f.rgb[20:120, 20:160].astype(np.float64)  # the bare table
    assert patch.std(axis=(0, 1)) == pytest.approx([6.0, 6.0, 6.0], rel=0.08)
    clean = render_scene(
        ellipse(30.0, 20.0),
        seed=2,
        layout=SceneLayout(clutter=False),
        sensor=SensorModel(light=0.0, blur=0.0, noise_sigma=0.0),
    )
    assert clean.rgb[20:120, 20:160].std(axis=(0, 1)).max() == 0.0


def test_silhouette_from_kimia():
    c = silhouette(KIMIA / "trainimage2_1.png", 150.0)
    assert np.ptp(c, axis=0).max() == pytest.approx(150.0)
    assert np.allclose(contour_moments(c).centroid, 0.0, atol=1e-5)
    f = render_scene(c, seed=0)
    assert f.object_mask.sum() > 5000


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"colour": "teal"}, "unknown colour"),
        ({"colour": (0, 300, 0)}, "BGR triple"),
        ({"target_style": "dashed"}, "target_style"),
        ({"object_depth": -5.0}, "object_depth"),
    ],
)
def test_bad_parameters_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        render_scene(ellipse(30.0, 20.0), ellipse(20.0, 10.0), layout=SceneLayout(**kwargs))


def test_frame_validation():
    rgb = np.zeros((4, 5, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="same size"):
        Frame(rgb=rgb, depth=np.zeros((4, 4), np.float32), camera=KinectCamera(5, 4))
    with pytest.raises(ValueError, match="float"):
        Frame(rgb=rgb, depth=np.zeros((4, 5), np.uint16), camera=KinectCamera(5, 4))
    with pytest.raises(ValueError, match="camera is 640 x 480"):
        Frame(rgb=rgb, depth=np.zeros((4, 5), np.float32))
    with pytest.raises(ValueError, match="uint8"):
        Frame(rgb=rgb.astype(float), depth=np.zeros((4, 5), np.float32))


def _quiet() -> SensorModel:
    return SensorModel(noise_sigma=0.0, blur=0.0, light=0.0, depth_holes=0.0)


def test_default_fingertip_radius_is_half_the_barrett_finger_width():
    assert SceneLayout().fingertip_radius == BarrettHand().finger_width / 2


def test_fingertips_appear_where_asked_and_occlude_the_sponge():
    obj = rounded_rectangle(100.0, 70.0, 5.0)
    tips = np.array([[-30.0, 10.0], [25.0, -15.0], [50.0, 0.0]])  # two inside, one on the edge
    layout = SceneLayout(object_depth=600.0, fingertips=tips)
    bare = render_scene(obj, seed=5, sensor=_quiet(), layout=SceneLayout(object_depth=600.0))
    f = render_scene(obj, seed=5, sensor=_quiet(), layout=layout)
    centres = np.rint(layout.view(f.camera).pixels_from_palm(tips)).astype(int)
    for k, (x, y) in enumerate(centres):
        assert tuple(f.rgb[y, x]) == FINGERTIP_COLOUR
        # depth readings are noisy (sigma about 1 mm at 600 mm): the median of a 5 x 5 patch
        patch = np.s_[y - 2 : y + 3, x - 2 : x + 3]
        assert np.median(f.depth[patch]) == pytest.approx(600.0 - FINGERTIP_HEIGHT, abs=0.5)
        if k < 2:  # under the inner tips the sponge is hidden: without tips it is sponge red
            assert bare.rgb[y, x, 2] > 150 and bare.rgb[y, x, 0] < 80
            assert np.median(bare.depth[patch]) == pytest.approx(600.0, abs=0.5)
    # the tip covers a disc of its radius: a pixel 8 mm off the centre is tip, 15 mm is not
    mm_px = layout.view(f.camera).mm_per_px
    x, y = centres[0]
    assert tuple(f.rgb[y, x + round(8.0 / mm_px)]) == FINGERTIP_COLOUR
    assert tuple(f.rgb[y, x + round(15.0 / mm_px)]) == tuple(bare.rgb[y, x + round(15.0 / mm_px)])
    # the ground-truth object mask is the whole true shape, occluded or not
    assert np.array_equal(f.object_mask, bare.object_mask)


def test_fingertip_colour_is_distinct_from_every_sponge_colour():
    tip = np.asarray(FINGERTIP_COLOUR, float)
    for colour in SPONGE_COLOURS.values():
        assert np.abs(tip - colour).max() > 60.0


def test_fingertips_replace_the_clutter_fingers_and_keep_the_rest_of_the_frame():
    obj = ellipse(40.0, 30.0)
    tips = np.array([[-50.0, 0.0], [50.0, 0.0], [0.0, 45.0]])
    plain = render_scene(obj, ellipse(30.0, 20.0), seed=2, layout_seed=9, sensor=_quiet())
    tipped = render_scene(
        obj,
        ellipse(30.0, 20.0),
        seed=2,
        layout_seed=9,
        sensor=_quiet(),
        layout=SceneLayout(fingertips=tips),
    )
    finger = np.all(plain.rgb == (58, 58, 62), axis=2)
    assert finger.sum() > 500  # the randomly spread fingers are drawn without tips
    assert not np.all(tipped.rgb == (58, 58, 62), axis=2).any()
    # away from the hand (palm, fingers, tips) the frames are the same: clutter and card stay
    view = SceneLayout().view(plain.camera)
    yy, xx = np.mgrid[0 : plain.shape[0], 0 : plain.shape[1]]
    reach = (70.0 + 110.0 + 25.0) / view.camera.mm_per_px(630.0)
    far = np.hypot(xx - view.palm_centre_px[0], yy - view.palm_centre_px[1]) > reach
    assert np.array_equal(plain.rgb[far], tipped.rgb[far])
    assert np.array_equal(plain.depth[far], tipped.depth[far], equal_nan=True)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fingertips": np.zeros((3, 3))}, "fingertips"),
        ({"fingertips": np.array([[0.0, np.nan]])}, "fingertips"),
        ({"fingertip_radius": 0.0}, "fingertip_radius"),
    ],
)
def test_bad_fingertips_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SceneLayout(**kwargs)


def test_palm_view_round_trip_and_matches_the_rendered_object():
    rng = np.random.default_rng(0)
    layout = SceneLayout(object_depth=640.0, palm_centre_px=(300.5, 250.25))
    f = render_scene(rounded_rectangle(90.0, 60.0, 8.0), seed=1, layout=layout)
    view = layout.view(f.camera)
    assert np.allclose(view.pixels_from_palm(rounded_rectangle(90.0, 60.0, 8.0)), f.object_px)
    for _ in range(20):
        mm = rng.uniform(-80.0, 80.0, size=(7, 2))
        assert np.allclose(view.palm_from_pixels(view.pixels_from_palm(mm)), mm, atol=1e-9)
    assert np.allclose(view.pixels_from_palm(np.zeros((1, 2))), [layout.palm_centre_px])
    assert view.mm_per_px == pytest.approx(640.0 / f.camera.focal_px)
    with pytest.raises(ValueError, match="palm_centre_px"):
        PalmView(f.camera, (np.nan, 1.0), 600.0)
    with pytest.raises(ValueError, match="depth"):
        PalmView(f.camera, (1.0, 1.0), -1.0)


@pytest.mark.parametrize(
    "bad", [(True, 240.0), (320.0, "240"), "32", (1.0, 2.0, 3.0), (np.inf, 1.0)]
)
def test_layout_pixel_pairs_refuse_booleans_strings_and_other_shapes(bad):
    # the layout's pixel pairs share vision.camera.check_pixel with the seeds and Frame
    for name in ("palm_centre_px", "target_centre_px"):
        with pytest.raises(ValueError, match=name):
            SceneLayout(**{name: bad})
    assert SceneLayout(palm_centre_px=(np.int64(300), 250.5)).palm_centre_px == (300.0, 250.5)
    assert SceneLayout(target_centre_px=None).target_centre_px is None
