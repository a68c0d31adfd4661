"""Figures of the paper for a planning result: Fig. 6, Fig. 7 and a Fig. 12-style grasp.

Matplotlib is imported here only (Agg backend, files written as PNG).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner import PlanResult
from planner.heuristic.regions import Regions
from planner.prepared import PreparedTask

__all__ = [
    "FINGERS",
    "INITIAL",
    "TARGET",
    "FINAL",
    "closed_polygon",
    "draw_reshaping",
    "palm_axes",
    "plot_distance_map",
    "plot_grasp",
    "plot_regions",
    "pyplot",
    "save_figure",
]


INITIAL = "#1f5fbf"  # blue
TARGET = "#d4a017"  # gold
FINGERS = ("#1f5fbf", "#d62728", "#2ca02c")  # F1 blue, F2 red, F3 green
FINAL = "#7b2d8e"  # purple, Fig. 12's final contour


def pyplot():
    """matplotlib's pyplot on the non-interactive Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def closed_polygon(c: np.ndarray) -> np.ndarray:
    """The contour (N, 2) with its first point repeated at the end, for plotting."""
    return np.vstack([c, c[:1]])


def draw_reshaping(
    ax,
    task,
    finals=(),
    *,
    fingertips=None,
    radius: float = 0.0,
    contacts=None,
    lw: float = 1.6,
) -> None:
    """Draw a Fig. 12-style picture of a closed loop on ``ax``.

    Parameters
    ----------
    ax : matplotlib Axes
    task : planner.Task
        Initial contour (blue) and target (gold), mm.
    finals : sequence of (contour, label, style)
        Final contours (purple), each with its legend label and extra ``plot`` keywords.
    fingertips : ndarray, shape (3, 2), optional
        Fingertip centres, mm, drawn as discs of ``radius`` in the fingers' colours.
    radius : float
        Fingertip radius, mm.
    contacts : ndarray, shape (3, 2), optional
        The grasp's contacts, mm, drawn as dots in the fingers' colours.
    lw : float
        Line width of the initial and target contours (finals are 0.2 wider by default).
    """
    plt = pyplot()
    ax.plot(*closed_polygon(task.initial).T, color=INITIAL, lw=lw, label="initial")
    ax.plot(*closed_polygon(task.target).T, color=TARGET, lw=lw, label="target")
    for contour, label, style in finals:
        ax.plot(
            *closed_polygon(contour).T, **{"color": FINAL, "lw": lw + 0.2, **style}, label=label
        )
    if fingertips is not None:
        for tip, colour in zip(fingertips, FINGERS, strict=True):
            ax.add_patch(plt.Circle(tip, radius, color=colour, alpha=0.45, lw=0))
    if contacts is not None:
        for f, (c, colour) in enumerate(zip(contacts, FINGERS, strict=True)):
            ax.plot(*c, "o", color=colour, ms=4, label=f"F{f + 1} contact")


def palm_axes(ax, title: str) -> None:
    """Equal-aspect palm-frame axes in the image's orientation (y down), mm, with a title."""
    ax.set_aspect("equal")
    ax.invert_yaxis()  # palm frame keeps the image orientation (y down)
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(title, fontsize=10)


def plot_distance_map(result: PlanResult, path: str | Path) -> Path:
    """Fig. 6: distance map projected on the target contour and the distance graph.

    Parameters
    ----------
    result : PlanResult
        A heuristic planning result (``details.prepared`` is used).
    path : str or Path
        Output PNG file.

    Returns
    -------
    Path
        The file written.
    """
    plt = pyplot()
    prep: PreparedTask = result.details.prepared
    dist = prep.distance_target
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.5))
    a.plot(*closed_polygon(prep.initial).T, color=INITIAL, lw=1.5, label="initial")
    sc = a.scatter(prep.target[:, 0], prep.target[:, 1], c=dist, cmap="viridis", s=10)
    fig.colorbar(sc, ax=a, label="distance to initial contour [mm]")
    palm_axes(a, "(a) distance map on the target contour")
    a.legend(loc="upper right", fontsize=8)
    s = np.arange(dist.size) * prep.spacing_target
    mu, sigma = dist.mean(), dist.std()
    b.plot(s, dist, color=TARGET, lw=1.5, label="distance")
    b.axhline(mu, color="k", lw=1.0, label=f"mean {mu:.1f} mm")
    b.axhspan(mu - sigma, mu + sigma, color="0.85", label=f"std {sigma:.1f} mm")
    b.set_xlabel("arc length along the target contour [mm]")
    b.set_ylabel("distance [mm]")
    b.set_title("(b) distance graph", fontsize=10)
    b.legend(fontsize=8)
    return save_figure(fig, path)


def plot_regions(result: PlanResult, path: str | Path) -> Path:
    """Fig. 7: grasp regions, their polar association and the eliminated pull regions.

    Parameters
    ----------
    result : PlanResult
        A heuristic planning result (``details.regions`` is used).
    path : str or Path
        Output PNG file.

    Returns
    -------
    Path
        The file written.
    """
    plt = pyplot()
    prep: PreparedTask = result.details.prepared
    regions: Regions = result.details.regions
    cmap = plt.get_cmap("tab20")
    fig = plt.figure(figsize=(11, 4.8), layout="constrained")
    a = fig.add_subplot(1, 2, 1, projection="polar")
    b = fig.add_subplot(1, 2, 2)
    # the angles of the image's y-down frame: 0 at the right, +90 deg (+y) at the
    # bottom, so the shapes stand the same way up as in panel (d) and the other figures
    a.set_theta_zero_location("E")
    a.set_theta_direction(-1)
    centre = prep.centre
    ri = np.hypot(*(prep.initial - centre).T)
    rt = np.hypot(*(prep.target - centre).T)
    a.plot(
        np.append(prep.theta_initial, prep.theta_initial[0]),
        np.append(ri, ri[0]),
        color=INITIAL,
        lw=1.0,
        label="initial $C_I$",
    )
    a.plot(
        np.append(prep.theta_target, prep.theta_target[0]),
        np.append(rt, rt[0]),
        color=TARGET,
        lw=1.0,
        label="target",
    )
    b.plot(*closed_polygon(prep.initial).T, color=INITIAL, lw=1.0)
    b.plot(*closed_polygon(prep.target).T, color=TARGET, lw=1.0)
    for i, (tidx, iidx) in enumerate(zip(regions.target_idx, regions.initial_idx, strict=True)):
        colour = cmap(i % 20)
        a.plot(prep.theta_target[tidx], rt[tidx], color=colour, lw=3)
        a.plot(prep.theta_initial[iidx], ri[iidx], color=colour, lw=3)
        b.plot(*prep.target[tidx].T, color=colour, lw=3)
        b.plot(*prep.initial[iidx].T, color=colour, lw=3)
    for run in regions.pull_runs:
        pts = prep.target[run]
        mid = pts.mean(axis=0)
        radius = 0.6 * np.ptp(pts, axis=0).max() + 3.0
        b.add_patch(plt.Circle(mid, radius, fill=False, ls="--", color="k"))
        a.plot(prep.theta_target[run], rt[run], color="k", lw=1, ls="--")
    a.set_title("(b, c) regions in polar coordinates", fontsize=10)
    a.legend(loc="lower left", fontsize=7)
    palm_axes(b, "(d) association; dashed circles: pull regions (eliminated)")
    return save_figure(fig, path)


def plot_grasp(result: PlanResult, path: str | Path, *, title: str | None = None) -> Path:
    """Fig. 12-style picture of the selected grasp.

    Initial contour blue, target gold, F1's path blue, F2's red, F3's green, drawn from
    the convergence point to beyond each contact.

    Parameters
    ----------
    result : PlanResult
        Any planning result; without a grasp the contours are drawn with the reason.
    path : str or Path
        Output PNG file.
    title : str, optional
        Figure title.

    Returns
    -------
    Path
        The file written.
    """
    plt = pyplot()
    prep: PreparedTask = result.details.prepared
    # constrained layout leaves room for the legend beside the axes (tight_layout
    # clipped it and the y label: "F1 beta=36 de")
    fig, ax = plt.subplots(figsize=(7.5, 5.5), layout="constrained")
    ax.plot(*closed_polygon(prep.initial).T, color=INITIAL, lw=2, label="initial")
    ax.plot(*closed_polygon(prep.target).T, color=TARGET, lw=2, label="target")
    ax.plot(*prep.centre, "k+", ms=10, label="palm centre")
    g = result.best
    if g is not None:
        for f, name in enumerate(("F1", "F2", "F3")):
            c = g.contacts[f]
            u = c - g.convergence
            end = c + 15.0 * u / np.linalg.norm(u)
            ax.plot([g.convergence[0], end[0]], [g.convergence[1], end[1]], color=FINGERS[f], lw=2)
            ax.plot(
                *c,
                "o",
                color=FINGERS[f],
                ms=7,
                label=f"{name} beta={np.degrees(g.beta[f]):.0f} deg",
            )
        ax.plot(*g.convergence, "kx", ms=8, label="convergence")
        text = f"theta_c={np.degrees(g.theta_c):.1f} deg, phi={np.degrees(g.phi):.1f} deg"
    else:
        text = f"no grasp: {result.reason}"
    palm_axes(ax, title or f"{result.method}: {text}")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    return save_figure(fig, path)


def save_figure(fig, path: str | Path) -> Path:
    """Write ``fig`` as a PNG at ``path`` (folders created), close it (also when the
    write fails), return the path.

    A figure made without a layout engine is laid out by ``tight_layout`` first; one
    made with its own (``layout="constrained"``, which also makes room for legends
    beside the axes) keeps it.
    """
    import matplotlib.pyplot as plt

    out = Path(path)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        if fig.get_layout_engine() is None:
            fig.tight_layout()
        fig.savefig(out, dpi=110)
    finally:  # a failed write (a folder in the way, a full disk) leaves no figure open
        plt.close(fig)
    return out
