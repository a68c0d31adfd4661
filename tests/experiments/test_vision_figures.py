"""Fig. 5 pictures and the vision benchmark (smoke tests: files written, keys returned)."""

import math

import numpy as np
import pytest

from experiments import bench_vision
from experiments.vision_figures import plot_aligned_task, plot_logpolar
from vision import (
    SceneLayout,
    define_task,
    detect_contour,
    random_blob,
    render_scene,
    rounded_rectangle,
)


@pytest.fixture(scope="module")
def frame():
    return render_scene(
        rounded_rectangle(110.0, 70.0, 14.0, angle=0.3),
        random_blob(45.0, seed=3, roughness=0.3) @ np.diag([1.3, 0.8]),
        seed=1,
        layout=SceneLayout(target_rotation=math.radians(30.0), target_depth=800.0),
    )


def _is_png(path):
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_logpolar_writes_a_png(tmp_path, frame):
    out = plot_logpolar(frame.rgb, frame.object_seed, tmp_path / "fig5a.png")
    assert out.exists() and _is_png(out)
    contour, details = detect_contour(frame.rgb, frame.object_seed, return_details=True)
    again = plot_logpolar(
        frame.rgb, frame.object_seed, tmp_path / "again.png", details=details, contour=contour
    )
    assert _is_png(again)


def test_plot_aligned_task_writes_a_png(tmp_path, frame):
    out = plot_aligned_task(define_task(frame), tmp_path / "fig5b.png")
    assert out.exists() and _is_png(out)


def test_bench_reports_the_figures_of_the_issue():
    lines = []
    out = bench_vision.run(report=lines.append, repeats=1, compare=False, track_steps=3)
    assert {"detect_ms", "track_ms", "ours_iou", "track_iou"} <= set(out)
    assert out["ours_iou"] >= 0.98 and out["track_iou"] >= 0.98
    assert any("detect_contour" in line for line in lines)


def test_bench_comparison_runs():
    # scikit-image is a test and benchmark dependency (extras "test" and "bench").
    lines = []
    out = bench_vision.run(report=lines.append, repeats=1, skimage_iter=2, track_steps=2)
    assert len(out["per_frame"]) == 4 and out["speedup"] > 0
    assert any("morphological_chan_vese" in line for line in lines)
