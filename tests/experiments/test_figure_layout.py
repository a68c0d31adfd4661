"""The demo's figures show everything they draw, the same way up in every panel.

Reviewer's figure defects: Fig. 7's polar panels had +90 deg at the top (y up) while
panel (d) and the other figures keep the image's y down, so the heart stood upside down
between two panels; Fig. 12's legend ("F1 beta=36 de") and y label were cut off by the
figure's edge; Fig. 5b's legend sat on the palm-centre marker.

The figures are inspected as they were drawn for the PNG: ``Figure.savefig`` is wrapped
to keep each figure with its renderer once written.
"""

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

from experiments import figures, vision_figures
from experiments.scenarios import demo_frame
from planner import plan
from vision import define_task

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def demo():
    task = define_task(demo_frame())
    return task, plan(task, method="heuristic")


@pytest.fixture
def drawn(monkeypatch):
    """The (figure, renderer) of each ``savefig`` call, in order."""
    saved = []
    original = Figure.savefig

    def savefig(self, *args, **kwargs):
        result = original(self, *args, **kwargs)
        saved.append((self, self.canvas.get_renderer()))
        return result

    monkeypatch.setattr(Figure, "savefig", savefig)
    return saved


def _draw(kind, demo, tmp_path, drawn):
    task, result = demo
    path = tmp_path / f"{kind}.png"
    if kind == "fig5b":
        vision_figures.plot_aligned_task(task, path)
    elif kind == "fig7":
        figures.plot_regions(result, path)
    else:
        figures.plot_grasp(result, path)
    assert path.stat().st_size > 0
    assert len(drawn) == 1
    return drawn[0]


def _inside(inner, outer, tol=0.5):
    return (
        inner.x0 >= outer.x0 - tol
        and inner.y0 >= outer.y0 - tol
        and inner.x1 <= outer.x1 + tol
        and inner.y1 <= outer.y1 + tol
    )


@pytest.mark.parametrize("kind", ["fig5b", "fig7", "fig12"])
def test_axes_labels_and_legends_lie_inside_the_canvas(kind, demo, tmp_path, drawn):
    fig, renderer = _draw(kind, demo, tmp_path, drawn)
    legends = 0
    for ax in fig.axes:
        # the axes with its title, tick and axis labels, and its legend
        box = ax.get_tightbbox(renderer)
        assert _inside(box, fig.bbox), (kind, ax.name, box.bounds, fig.bbox.bounds)
        legend = ax.get_legend()
        if legend is not None:
            legends += 1
            extent = legend.get_window_extent(renderer)
            assert _inside(extent, fig.bbox), (kind, extent.bounds, fig.bbox.bounds)
        for text in (ax.xaxis.label, ax.yaxis.label, ax.title):
            if text.get_text():
                extent = text.get_window_extent(renderer)
                assert _inside(extent, fig.bbox), (kind, text.get_text(), extent.bounds)
    assert legends >= 1


@pytest.mark.parametrize("kind", ["fig5b", "fig12"])
def test_the_legend_leaves_the_palm_centre_marker_visible(kind, demo, tmp_path, drawn):
    fig, renderer = _draw(kind, demo, tmp_path, drawn)
    (ax,) = [a for a in fig.axes if a.get_legend() is not None]
    (marker,) = [line for line in ax.get_lines() if line.get_label() == "palm centre"]
    centre = ax.transData.transform(np.column_stack(marker.get_data()))[0]
    half = marker.get_markersize() * fig.dpi / 72.0 / 2.0  # points to pixels
    legend = ax.get_legend().get_window_extent(renderer)
    clear = (
        centre[0] + half < legend.x0
        or centre[0] - half > legend.x1
        or centre[1] + half < legend.y0
        or centre[1] - half > legend.y1
    )
    assert clear, (kind, centre, legend.bounds)
    # and the marker is drawn inside the axes, not pushed out of view
    assert ax.bbox.contains(*centre)


def test_polar_panels_turn_like_the_image_frame(demo, tmp_path, drawn):
    fig, _ = _draw("fig7", demo, tmp_path, drawn)
    (polar,) = [a for a in fig.axes if a.name == "polar"]
    (cartesian,) = [a for a in fig.axes if a.name != "polar"]
    assert polar.get_theta_direction() == -1  # +90 deg (+y) at the bottom, as y down
    assert polar.get_theta_offset() == pytest.approx(0.0)  # 0 deg at the right
    # independent cross-check: each target point lies in the same direction from the
    # palm centre on the screen in the polar panel and in panel (d)
    prep = demo[1].details.prepared
    r = np.hypot(*(prep.target - prep.centre).T)
    keep = r > 0.2 * r.max()
    on_polar = polar.transData.transform(np.column_stack([prep.theta_target, r])[keep])
    on_polar -= polar.transData.transform([[0.0, 0.0]])
    on_image = cartesian.transData.transform(prep.target[keep])
    on_image -= cartesian.transData.transform([prep.centre])
    cos = np.sum(on_polar * on_image, axis=1) / (
        np.linalg.norm(on_polar, axis=1) * np.linalg.norm(on_image, axis=1)
    )
    assert cos.min() > 0.99, cos.min()
