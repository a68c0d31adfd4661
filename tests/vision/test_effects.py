"""Rendered real-life effects (issue 13) and detection on them with the mixture model."""

import hashlib

import numpy as np
import pytest

from vision import SceneLayout, SensorModel, detect_contour, fill_contour, render_scene
from vision.scene import ellipse, rounded_rectangle

SPONGE = rounded_rectangle(100.0, 66.0, 10.0, angle=0.25)


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


def _digest(frame) -> str:
    h = hashlib.sha256(frame.rgb.tobytes())
    h.update(np.nan_to_num(frame.depth, nan=-1.0).tobytes())
    return h.hexdigest()[:16]


def test_default_options_leave_the_frame_pixel_identical():
    """The new options at their defaults draw exactly what the renderer drew before."""
    plain = render_scene(SPONGE, ellipse(50.0, 28.0), seed=3)
    explicit = render_scene(
        SPONGE,
        ellipse(50.0, 28.0),
        seed=3,
        layout=SceneLayout(scouring=0.0, pores=0.0, specular=0.0, shadow=0.0, palm_colour=None),
    )
    assert _digest(plain) == _digest(explicit)
    # digest of the same frame rendered by the renderer before issue 13 (commit 1a6c9e9)
    assert _digest(plain) == PRE_ISSUE_DIGEST


PRE_ISSUE_DIGEST = "5d11dd7edb2f3669"

EFFECTS = {
    "two-coloured sponge": dict(colour="yellow", scouring=0.35),
    "strong pores": dict(colour="orange", pores=1.0),
    "specular highlight": dict(colour="red", specular=0.8),
    "finger's shadow": dict(colour="blue", shadow=0.45),
}


@pytest.mark.parametrize("name", list(EFFECTS))
@pytest.mark.parametrize("seed", [0, 1])
def test_each_effect_is_detected(name, seed):
    frame = render_scene(SPONGE, seed=seed, layout=SceneLayout(**EFFECTS[name]))
    contour = detect_contour(
        frame.rgb, frame.object_seed, region_model="mixture", depth=frame.depth
    )
    assert iou(fill_contour(contour, frame.shape), frame.object_mask) >= 0.97


def test_each_effect_changes_the_frame():
    base = render_scene(SPONGE, seed=0, layout=SceneLayout(colour="yellow"))
    for name, opts in EFFECTS.items():
        f = render_scene(SPONGE, seed=0, layout=SceneLayout(**{"colour": "yellow", **opts}))
        changed = np.any(f.rgb != base.rgb, axis=2)
        assert changed[f.object_mask].mean() > 0.05 or name == "finger's shadow", name
        assert changed.any(), name


@pytest.mark.parametrize("region_model", ["mixture", "gaussian"])
def test_two_coloured_sponge_is_found_whole_from_a_seed_on_one_colour(region_model):
    """The seed lies on the yellow; the coarse front starts at the sponge's extent (its
    strongest edge along the rays), not a fixed distance from the seed, so both region
    models take the green layer in (the mixture with depth or without)."""
    frame = render_scene(SPONGE, seed=1, layout=SceneLayout(colour="yellow", scouring=0.5))
    seed, truth = frame.object_seed, frame.object_mask
    assert frame.rgb[int(seed[1]), int(seed[0]), 1] > 150  # the seed is on the yellow
    for depth in (None, frame.depth) if region_model == "mixture" else (None,):
        contour = detect_contour(frame.rgb, seed, region_model=region_model, depth=depth)
        assert iou(fill_contour(contour, frame.shape), truth) >= 0.97


PALM_LIKE = SceneLayout(colour=(70, 120, 150), palm_colour=(78, 124, 146), clutter=False)


@pytest.mark.parametrize("seed", [0, 1])
def test_palm_close_to_the_sponge_is_separated_by_depth_only(seed):
    frame = render_scene(SPONGE, seed=seed, layout=PALM_LIKE)
    truth = frame.object_mask
    with_depth = detect_contour(
        frame.rgb, frame.object_seed, region_model="mixture", depth=frame.depth
    )
    assert iou(fill_contour(with_depth, frame.shape), truth) >= 0.97
    try:
        without = iou(
            fill_contour(
                detect_contour(frame.rgb, frame.object_seed, region_model="mixture"),
                frame.shape,
            ),
            truth,
        )
    except ValueError:
        without = 0.0
    assert without < 0.9  # colour alone cannot tell the sponge from this palm


def test_depth_holes_are_unknown_not_near():
    """Holes over the palm (0 or NaN) must not pull the palm into the object."""
    frame = render_scene(SPONGE, seed=2, layout=PALM_LIKE, sensor=SensorModel(depth_holes=0.3))
    depth = np.nan_to_num(frame.depth, nan=0.0)  # a Kinect's 0 = no reading
    contour = detect_contour(frame.rgb, frame.object_seed, region_model="mixture", depth=depth)
    assert iou(fill_contour(contour, frame.shape), frame.object_mask) >= 0.97


def test_bad_effect_options_are_refused():
    for kwargs in (
        dict(scouring=1.0),
        dict(pores=-0.1),
        dict(specular=1.5),
        dict(shadow=1.0),
        dict(palm_colour=(1, 2)),
    ):
        with pytest.raises(ValueError):
            SceneLayout(**kwargs)


@pytest.mark.parametrize("fraction", [0.1, 0.2, 0.3])
def test_a_thin_scouring_layer_is_kept_with_depth(fraction):
    """A layer of a tenth to a third of the sponge's width: the paper's single Gaussian
    leaves it out (IoU 0.69-0.88 here), the mixture with depth keeps it."""
    frame = render_scene(
        rounded_rectangle(100.0, 70.0, 5.0),
        seed=1,
        layout=SceneLayout(colour="red", scouring=fraction),
    )
    contour = detect_contour(
        frame.rgb, frame.object_seed, region_model="mixture", depth=frame.depth
    )
    assert iou(fill_contour(contour, frame.shape), frame.object_mask) >= 0.97
