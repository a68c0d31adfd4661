"""Shapes and reshaping tasks: the canonical tasks and Kimia-99 silhouette tasks.

Contours are in mm, counter-clockwise, centred on the palm centre unless stated.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from planner import Task
from planner.contour import check_contour, signed_area

DATA = Path(__file__).parent / "data" / "kimia99"


def rounded_rectangle(width: float, height: float, radius: float = 4.0, n: int = 400) -> np.ndarray:
    """Rectangle of ``width`` x ``height`` mm with corner radius ``radius`` mm, (n, 2)."""
    if not (0 <= radius < min(width, height) / 2):
        raise ValueError(f"radius must be in [0, {min(width, height) / 2}), received {radius}")
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    # Superellipse-free construction: clamp a circle of the corner radius to the box.
    hx, hy = width / 2 - radius, height / 2 - radius
    x = np.sign(c) * hx + radius * c
    y = np.sign(s) * hy + radius * s
    return check_contour(np.column_stack([x, y]))


def ellipse(a: float, b: float, n: int = 400, rotation: float = 0.0) -> np.ndarray:
    """Ellipse with semi-axes ``a`` (x) and ``b`` (y) mm, rotated by ``rotation`` rad."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = np.column_stack([a * np.cos(t), b * np.sin(t)])
    return _rotate(pts, rotation)


def heart(size: float = 90.0, n: int = 400) -> np.ndarray:
    """Heart of about ``size`` mm across, its concavity toward +y, centroid at the origin."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    x = 16 * np.sin(t) ** 3
    y = 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t) - np.cos(4 * t)
    pts = np.column_stack([x, y]) * (size / 32.0)
    return _centred(check_contour(pts))


def _rotate(pts: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return check_contour(pts @ np.array([[c, -s], [s, c]]).T)


def _centred(pts: np.ndarray) -> np.ndarray:
    x, y = pts[:, 0], pts[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = 0.5 * cross.sum()
    cx = ((x + xn) * cross).sum() / (6 * a)
    cy = ((y + yn) * cross).sum() / (6 * a)
    return pts - [cx, cy]


def canonical_tasks() -> dict[str, Task]:
    """The canonical reshaping tasks used by the demo, the tests and the benchmarks.

    Returns
    -------
    dict of str to Task
        ``sponge-heart``: a 100 x 70 mm sponge toward a heart (the demo task, Fig. 5b);
        ``round-heart``: a rounder object toward a heart (Fig. 12b);
        ``cross-ellipse``: a target longer than the object in y, shorter in x (Fig. 12c);
        ``square-squeeze``: an 80 mm square toward a 56 x 80 mm rectangle;
        ``sponge-diamond``: the sponge toward a diamond rotated 20 deg.
    """
    return {
        "sponge-heart": Task(rounded_rectangle(100.0, 70.0, 5.0), heart(88.0)),
        "round-heart": Task(ellipse(44.0, 40.0), heart(80.0)),
        "cross-ellipse": Task(ellipse(44.0, 40.0), ellipse(30.0, 48.0)),
        "square-squeeze": Task(
            rounded_rectangle(80.0, 80.0, 4.0), rounded_rectangle(56.0, 80.0, 4.0)
        ),
        "sponge-diamond": Task(
            rounded_rectangle(100.0, 70.0, 5.0),
            _rotate(np.array([[45.0, 0.0], [0.0, 38.0], [-45.0, 0.0], [0.0, -38.0]]), 0.35),
        ),
    }


def kimia_names() -> list[str]:
    """Names of the bundled Kimia-99 silhouettes (file stems)."""
    return sorted(p.stem for p in DATA.glob("*.png"))


@cache
def kimia_contour(name: str, size: float = 90.0) -> np.ndarray:
    """Outer contour of a Kimia-99 silhouette, scaled to ``size`` mm across, centred.

    Parameters
    ----------
    name : str
        File stem, e.g. ``"trainimage1_1"``.
    size : float
        Largest extent of the returned contour, mm.

    Returns
    -------
    ndarray, shape (N, 2)
        Counter-clockwise contour in mm with its centroid at the origin.
    """
    import cv2

    path = DATA / f"{name}.png"
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise ValueError(f"no Kimia-99 silhouette named {name!r} in {DATA}")
    # Smooth the binary mask at 4x resolution so that the traced boundary never
    # touches itself at one-pixel necks, then trace and thin it to about 1 px steps.
    up = 4
    mask = cv2.resize((image > 127).astype(np.float32), None, fx=up, fy=up)
    mask = cv2.GaussianBlur(mask, (0, 0), up * 0.75)
    found, _ = cv2.findContours(
        (mask > 0.5).astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE
    )
    if not found:
        raise ValueError(f"silhouette {name!r} is empty")
    biggest = max(found, key=cv2.contourArea)
    pts = (biggest[::up, 0, :].astype(np.float64) + 0.5) / up
    pts = check_contour(pts, name=f"silhouette {name!r}")
    pts = _centred(pts)
    pts *= size / float(np.ptp(pts, axis=0).max())
    return pts if signed_area(pts) > 0 else pts[::-1]
