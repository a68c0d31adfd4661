"""Pictures of the vision front end, as in the paper's Fig. 5.

- :func:`plot_logpolar` (Fig. 5a): the coarse log-polar image about the seed with the
  vertical initial front and the front found by the fast level set, beside the camera
  image with that front mapped back, the crop, and the final contour.
- :func:`plot_aligned_task` (Fig. 5b): the initial object contour (blue) and the aligned,
  scaled target contour (gold) in millimetres in the palm frame.

Matplotlib is used through its object interface with the Agg canvas (no pyplot state,
no display needed).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from experiments.figures import closed_polygon
from planner.types import Task
from vision.segment import DetectionDetails, detect_contour

__all__ = ["plot_aligned_task", "plot_logpolar"]

_BLUE = "#1f5fbf"
_GOLD = "#d4a017"


def _figure(width: float, height: float, layout: str | None = None):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=120, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def plot_logpolar(
    image: np.ndarray,
    seed_xy: tuple[float, float],
    path: str | Path,
    *,
    details: DetectionDetails | None = None,
    contour: np.ndarray | None = None,
) -> Path:
    """Write Fig. 5a: the log-polar image with the found front, and the detection.

    Parameters
    ----------
    image : ndarray, shape (H, W, 3), uint8
        BGR camera image.
    seed_xy : tuple of float
        Seed pixel ``(x, y)`` (the focal point).
    path : str or Path
        Output PNG.
    details, contour : optional
        The output of ``detect_contour(image, seed_xy, return_details=True)``; computed
        here when not given.

    Returns
    -------
    Path
        The written file.
    """
    if details is None or contour is None:
        contour, details = detect_contour(image, seed_xy, return_details=True)
    if details.logpolar is None:
        raise ValueError("details come from tracking; plot_logpolar needs a detection")
    lp = details.logpolar
    n_rho, n_theta = lp.size
    fig = _figure(11.0, 4.6)
    ax_lp, ax_img = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.0, 1.6]})

    ax_lp.imshow(
        cv2.cvtColor(details.logpolar_image, cv2.COLOR_BGR2RGB),
        extent=(-0.5, n_rho - 0.5, n_theta - 0.5, -0.5),
        interpolation="nearest",
    )
    ax_lp.axvline(n_rho // 2 - 0.5, color="white", ls="--", lw=1.0, label="initial front")
    front = details.coarse.lin
    ax_lp.plot(front[:, 0], front[:, 1], "s", ms=2.5, mfc="none", mec=_GOLD, label="found front")
    ax_lp.set_xlabel("log radius (column)")
    ax_lp.set_ylabel("angle (row)")
    ax_lp.set_title(f"(a) log-polar image {n_rho} x {n_theta}")
    ax_lp.legend(loc="lower right", fontsize=7)

    x0, y0, x1, y1 = details.box
    pad = max(x1 - x0, y1 - y0) // 3
    h, w = image.shape[:2]
    vx0, vy0, vx1, vy1 = max(0, x0 - pad), max(0, y0 - pad), min(w, x1 + pad), min(h, y1 + pad)
    ax_img.imshow(
        cv2.cvtColor(np.ascontiguousarray(image[vy0:vy1, vx0:vx1]), cv2.COLOR_BGR2RGB),
        extent=(vx0 - 0.5, vx1 - 0.5, vy1 - 0.5, vy0 - 0.5),
        interpolation="nearest",
    )
    ax_img.plot(*details.front_px.T, ".", ms=2.0, color=_GOLD, label="coarse front")
    ax_img.plot(
        [x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], ":", color="white", lw=1.0, label="crop"
    )
    ax_img.plot(*closed_polygon(contour).T, "-", color="cyan", lw=1.0, label="contour")
    ax_img.plot(*seed_xy, "+", color="white", ms=8)
    ax_img.set_title(f"(b) detected contour, {contour.shape[0]} points")
    ax_img.legend(loc="lower right", fontsize=7)
    ax_img.set_xlabel("x (px)")
    ax_img.set_ylabel("y (px)")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    return out


def plot_aligned_task(task: Task, path: str | Path, *, title: str | None = None) -> Path:
    """Write Fig. 5b: the initial contour (blue) and the aligned target (gold), in mm.

    Parameters
    ----------
    task : planner.Task
        The reshaping task (palm frame, mm).
    path : str or Path
        Output PNG.
    title : str, optional
        Figure title.

    Returns
    -------
    Path
        The written file.
    """
    fig = _figure(5.5, 5.4, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(*closed_polygon(task.initial).T, "-", color=_BLUE, lw=2.0, label="initial contour")
    ax.plot(*closed_polygon(task.target).T, "-", color=_GOLD, lw=2.0, label="target contour")
    ax.plot(*task.centre, "k+", ms=10, label="palm centre")
    ax.set_aspect("equal")
    ax.invert_yaxis()  # the palm frame keeps the image orientation (y down)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.grid(True, lw=0.3)
    # below the axes: inside, "best" put it on the palm-centre marker (the contours
    # leave their middle free, and the single marker did not keep it away)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, fontsize=8)
    ax.set_title(title or "reshaping task (palm frame)")
    out = Path(path)
    fig.savefig(out)
    return out
