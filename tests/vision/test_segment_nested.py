"""An object inside the region found: a grey sponge on the grey palm.

With the paper's single Gaussian per region, a sponge of (90, 90, 90) or (160, 160,
160) on the palm (128, 126, 124), both unlike the table, came back as the palm disc
(136 mm across): one Gaussian of the sponge and the palm together explained them
better than the table's. The region is now split when the seed's part is surrounded
by the rest at an edge all round and the depth map says the rest lies behind it
(:func:`vision.segment._nested_part`). Without depth, or where the rest lies at the
part's depth (a label printed on a sponge, which looks the same in colour), the region
stays whole.
"""

from dataclasses import replace

import cv2
import numpy as np
import pytest

from experiments.scenarios import DEMO_LAYOUT, heart
from vision import define_task, detect_contour, fill_contour, render_scene, rounded_rectangle
from vision.segment import _nested_part


def _frame(colour):
    layout = replace(DEMO_LAYOUT, colour=colour, clutter=False)
    return render_scene(rounded_rectangle(100, 70, 5), heart(88), layout=layout)


@pytest.mark.parametrize("grey", [90, 160])
def test_a_grey_sponge_on_the_grey_palm_is_the_sponge(grey):
    frame = _frame((grey, grey, grey))
    contour = detect_contour(frame.rgb, frame.object_seed, depth=frame.depth)
    mask = fill_contour(contour, frame.shape)
    truth = frame.object_mask
    assert (mask & truth).sum() / (mask | truth).sum() >= 0.95  # the palm disc: 0.50
    extent = np.ptp(define_task(frame).initial, axis=0)
    assert np.all(np.abs(extent - [100.0, 70.0]) < 3.0), extent


def test_a_region_of_one_colour_is_not_split():
    # a uniform disc with a seed at its centre: 2-means splits any region in two, but
    # the halves meet in a gradient, not at an edge all round
    yy, xx = np.mgrid[0:200, 0:200]
    r = np.hypot(xx - 100, yy - 100)
    mask = r < 80
    feats = np.zeros((200, 200, 3), np.float32)
    feats[..., 0] = 100 + 0.5 * r  # lit brighter at the middle
    assert _nested_part(feats, mask, (100.0, 100.0), 2.0, _behind(mask)) is None


def _behind(part):
    """Depth of a part 600 mm from the camera on a support 30 mm behind it."""
    return np.where(part, 600.0, 630.0).astype(np.float32)


def test_an_enclosed_part_with_an_edge_all_round_is_split():
    yy, xx = np.mgrid[0:200, 0:200]
    rng = np.random.default_rng(0)
    mask = np.hypot(xx - 100, yy - 100) < 80
    inner = (np.abs(xx - 100) < 50) & (np.abs(yy - 100) < 35)  # 35 % of the disc
    feats = np.zeros((200, 200, 3), np.float32)
    feats[..., 0] = np.where(inner, 90, 128) + rng.normal(0, 4, (200, 200))
    found = _nested_part(feats, mask, (100.0, 100.0), 2.0, _behind(inner))
    assert found is not None
    part = found[0]
    assert (part & inner).sum() / (part | inner).sum() >= 0.97
    # the same part at the rest's depth is a label printed on the object
    flat = np.full((200, 200), 600.0, np.float32)
    assert _nested_part(feats, mask, (100.0, 100.0), 2.0, flat) is None
    # with no reading of the rest, nothing says it is a support
    unknown = np.where(inner, 600.0, np.nan).astype(np.float32)
    assert _nested_part(feats, mask, (100.0, 100.0), 2.0, unknown) is None
    # the same part touching the region's edge is one object of two colours
    side = (xx < 100) & mask
    feats[..., 0] = np.where(side, 90, 128) + rng.normal(0, 4, (200, 200))
    assert _nested_part(feats, mask, (60.0, 100.0), 2.0, _behind(side)) is None


def test_a_dark_spot_under_the_seed_is_not_split_off():
    # a random Kimia sponge whose seed fell on a dark blob 20 px across (6 % of it) came
    # back as the blob (IoU 0.07): a spot on an object is no object on a support
    yy, xx = np.mgrid[0:200, 0:200]
    rng = np.random.default_rng(1)
    mask = (np.abs(xx - 100) < 40) & (np.abs(yy - 100) < 30)
    spot = np.hypot(xx - 100, yy - 100) < 9  # 254 px of 4800
    feats = np.zeros((200, 200, 3), np.float32)
    feats[..., 0] = np.where(spot, 60, 140) + rng.normal(0, 4, (200, 200))
    assert _nested_part(feats, mask, (100.0, 100.0), 2.0, _behind(spot)) is None


def test_a_label_printed_on_a_sponge_is_not_split_off():
    # the red demo sponge with its middle printed 0.6 times darker (an ellipse over a
    # quarter of it): colour alone took the label for an object on a support (IoU 0.25)
    frame = _frame("red")
    rgb = frame.rgb.copy()
    ys, xs = np.nonzero(frame.object_mask)
    cx, cy = frame.object_seed
    label = np.zeros(frame.shape, np.uint8)
    axes = (int(0.55 * np.ptp(xs) / 2), int(0.55 * np.ptp(ys) / 2))
    cv2.ellipse(label, (int(cx), int(cy)), axes, 0, 0, 360, 1, -1)
    rgb[label > 0] = (rgb[label > 0] * 0.6).astype(np.uint8)
    truth = frame.object_mask
    for depth in (None, frame.depth):
        mask = fill_contour(detect_contour(rgb, frame.object_seed, depth=depth), frame.shape)
        assert (mask & truth).sum() / (mask | truth).sum() >= 0.97


@pytest.mark.parametrize("thickness", [6.0, 10.0])
def test_a_thin_grey_sponge_on_the_palm_is_the_sponge(thickness):
    # review E1: the check read 12 mm steps below the seed's surface (behind_seed), so a
    # sponge cloth 6-12 mm thick came back as the palm disc; the medians of the two
    # parts' readings differ by its thickness
    layout = replace(DEMO_LAYOUT, colour=(160, 160, 160), clutter=False)
    layout = replace(layout, palm_depth=layout.object_depth + thickness)
    frame = render_scene(rounded_rectangle(100, 70, 5), heart(88), layout=layout)
    extent = np.ptp(define_task(frame).initial, axis=0)
    assert np.all(np.abs(extent - [100.0, 70.0]) < 3.0), extent


def test_no_reading_near_the_seed_does_not_keep_the_palm():
    # review E1: a 60 px hole of depth around the seed left the palm disc (IoU 0.50)
    frame = _frame((90, 90, 90))
    depth = frame.depth.astype(np.float32).copy()
    x, y = (int(round(v)) for v in frame.object_seed)
    depth[y - 30 : y + 30, x - 30 : x + 30] = np.nan
    mask = fill_contour(detect_contour(frame.rgb, frame.object_seed, depth=depth), frame.shape)
    truth = frame.object_mask
    assert (mask & truth).sum() / (mask | truth).sum() >= 0.95
