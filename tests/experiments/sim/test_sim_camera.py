"""Rendered frames of the workcell: the vision front end recovers the simulated boundary."""

import numpy as np

from experiments.sim import Workcell
from planner.geometry import nearest_on_contour
from tests.experiments.sim.helpers import selected
from vision import detect_contour


def _squeezed(seed=0):
    task, grasp = selected("sponge-heart")
    cell = Workcell(task, grasp, seed=seed)
    cell.hand.move(np.full(3, 12.0))
    return cell


def test_detected_contour_matches_the_simulated_boundary_away_from_the_fingertips():
    cell = _squeezed()
    frame = cell.render()
    view = cell.view
    truth = view.pixels_from_palm(cell.state.contour)
    np.testing.assert_allclose(frame.object_px, truth, atol=1e-9)
    detected = detect_contour(frame.rgb, frame.object_seed)
    tips = view.pixels_from_palm(cell.hand.fingertips())
    radius = cell.hand.fingertip_radius / view.mm_per_px
    away = np.linalg.norm(truth[:, None] - tips[None], axis=2).min(axis=1) > radius + 3.0
    assert away.sum() > 0.5 * away.size
    gap = nearest_on_contour(truth[away], detected)[0]
    assert gap.mean() < 1.5
    # the squeeze is visible: the boundary moved by many pixels from the rest shape
    rest = view.pixels_from_palm(cell.mesh.nodes[cell.mesh.boundary])
    assert nearest_on_contour(rest, detected)[0].max() > 10.0


def test_fingertips_are_drawn_over_the_sponge():
    cell = _squeezed()
    frame = cell.render()
    view = cell.view
    for tip in view.pixels_from_palm(cell.hand.fingertips()):
        x, y = np.round(tip).astype(int)
        b, g, r = frame.rgb[y, x].astype(int)
        assert abs(r - b) < 40  # grey metal, not the red sponge
        assert np.isfinite(frame.depth[y, x]) and frame.depth[y, x] < view.depth


def test_frames_are_reproducible_and_noise_changes_between_them():
    first = [_squeezed().render() for _ in range(2)]
    assert np.array_equal(first[0].rgb, first[1].rgb)
    cell = _squeezed()
    a, b = cell.render(), cell.render()
    assert not np.array_equal(a.rgb, b.rgb)
    assert np.array_equal(a.object_mask, b.object_mask)


def test_write_figure_writes_a_png(tmp_path):
    from experiments.sim import FIGURE_NAME, write_figure

    path = write_figure(tmp_path / "out", travel=4.0)
    assert path == tmp_path / "out" / FIGURE_NAME
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20_000


def test_force_arrows_keep_their_scale_unless_the_longest_would_leave_the_object():
    from experiments.sim.figure import ARROW_REACH, ARROW_SCALE, arrow_scale

    # the 12 mm squeeze's forces at 4 mm / N stay within 0.3 of a 100 mm sponge
    assert arrow_scale(np.array([[7.0, 0.0], [0.0, 5.0]]), 100.0) == ARROW_SCALE
    # the 20 mm squeeze's 18.8 N: 75 mm at 4 mm / N, left the axes; now 30 mm long
    scale = arrow_scale(np.array([[0.0, -18.8], [10.0, 0.0]]), 100.0)
    assert np.isclose(scale, ARROW_REACH * 100.0 / 18.8)
    assert arrow_scale(np.zeros((0, 2)), 100.0) == ARROW_SCALE  # no closed contact
