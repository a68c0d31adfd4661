"""Scenario suites of the planner comparison: objects, targets, placements, rendered frames.

A :class:`Scenario` is an object contour and a target contour in mm, a placement (the
object's offset from the palm centre, the turn of the printed target) and a rendering
seed. Its :attr:`Scenario.frame` is the RGB-D frame the Kinect would see, rendered by
:func:`vision.render_scene` at the demo's geometry; :meth:`Scenario.task` is the task
that :func:`vision.define_task` reads from that frame, the way the demo starts. Every
planner of :mod:`experiments.compare` starts from that task, never from the contours
themselves, which only the figures and the reports read.

Suites (:func:`suite`):

* ``default``: 36 deterministic scenarios. Objects: rectangular sponges of three aspect
  ratios (1, 1.4, 2), a round and an oval foam, two irregular blobs and four Kimia-99
  silhouettes; targets: a heart, a narrower rectangle, the crossing ellipse of Fig. 12c,
  a circle, a diamond and Kimia-99 silhouettes scaled to the object. Ten scenarios turn
  the printed target (vision aligns it back by its main axis, paper III-C), twelve put
  the object 5-10 mm off the palm centre, and three ask for a target larger than the
  object almost everywhere: the fingers can only push, so these need pulling almost
  everywhere and no planner is expected to do much (:attr:`Scenario.expect` says so).
* ``quick``: four of them, for CI (a sponge toward a heart with an offset palm, an oval
  foam toward the crossing ellipse, a square sponge squeezed narrower with a turned
  target, a Kimia-99 object toward another, off the palm centre).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cache, cached_property

import numpy as np

from experiments.scenarios import DEMO_LAYOUT, heart, kimia_contour
from planner import Task
from vision import Frame, define_task, ellipse, random_blob, render_scene, rounded_rectangle

__all__ = ["SUITES", "Scenario", "diamond", "scenario", "suite"]

#: Names of the suites.
SUITES = ("default", "quick")

#: The ``quick`` suite: names of ``default`` scenarios.
QUICK = (
    "sponge-heart-offset",
    "oval-cross-ellipse",
    "square-narrower-turned",
    "kimia2b-kimia8-offset",
)


def diamond(width: float, height: float, *, angle: float = 0.0) -> np.ndarray:
    """A rhombus with diagonals ``width`` x ``height`` mm, its corners slightly rounded.

    Parameters
    ----------
    width, height : float
        Diagonals along the rotated x and y axes, mm.
    angle : float
        Rotation, radians from +x toward +y.

    Returns
    -------
    ndarray, shape (N, 2)
        Counter-clockwise contour, about 1 mm between points.
    """
    corners = np.array([[width / 2, 0.0], [0.0, height / 2], [-width / 2, 0.0], [0.0, -height / 2]])
    edges = [np.linspace(corners[i], corners[(i + 1) % 4], 40, endpoint=False) for i in range(4)]
    pts = np.concatenate(edges)
    c, s = np.cos(angle), np.sin(angle)
    return pts @ np.array([[c, -s], [s, c]]).T


@dataclass(frozen=True, eq=False)
class Scenario:
    """One reshaping scenario: contours in mm, placement, and its rendered frame.

    Attributes
    ----------
    name : str
        Unique name in its suite.
    object_mm : ndarray, shape (N, 2)
        The object's contour about its centroid, mm (palm-frame axes).
    target_mm : ndarray, shape (M, 2)
        The target shape, mm, in its own frame (printed on the card at its true size).
    offset : ndarray, shape (2,)
        Where the object's centroid lies in the palm frame, mm (0: on the palm centre,
        as the paper assumes).
    target_rotation : float
        Turn of the printed target on its card, rad (vision turns it back).
    seed : int
        Seed of the rendering (noise, clutter, light).
    expect : str
        What the scenario is expected to show ("" for an ordinary one), e.g. why it
        cannot be reached by pushing.
    """

    name: str
    object_mm: np.ndarray
    target_mm: np.ndarray
    offset: np.ndarray = field(default_factory=lambda: np.zeros(2))
    target_rotation: float = 0.0
    seed: int = 0
    expect: str = ""

    @property
    def placed_object(self) -> np.ndarray:
        """The object's contour where it lies on the palm, mm, shape (N, 2)."""
        return np.asarray(self.object_mm, dtype=np.float64) + self.offset

    @cached_property
    def frame(self) -> Frame:
        """The scenario's RGB-D frame at the demo's Kinect geometry (rendered once)."""
        layout = replace(DEMO_LAYOUT, target_rotation=float(self.target_rotation))
        return render_scene(self.placed_object, self.target_mm, layout=layout, seed=self.seed)

    def task(self) -> Task:
        """The task that vision reads from :attr:`frame` (:func:`vision.define_task`).

        Returns
        -------
        planner.Task
            Object and aligned target contours in mm, palm frame, centre (0, 0).
        """
        return _task_of(self)


@cache
def _task_of(scn: Scenario) -> Task:
    return define_task(scn.frame)


def _sponges() -> dict[str, np.ndarray]:
    return {
        "square": rounded_rectangle(80.0, 80.0, 4.0),
        "sponge": rounded_rectangle(100.0, 70.0, 5.0),
        "long": rounded_rectangle(110.0, 55.0, 5.0),
    }


def _build_default() -> list[Scenario]:
    """The 36 scenarios of the ``default`` suite (see the module docstring)."""
    sp = _sponges()
    round_foam = ellipse(42.0, 40.0)
    oval = ellipse(52.0, 34.0)
    blob_a = random_blob(42.0, seed=3, roughness=0.12)
    blob_b = random_blob(40.0, seed=11, roughness=0.15)
    kim = {k: kimia_contour(f"trainimage{k}", 90.0) for k in ("2_1", "6_7", "8_5", "2_7")}
    off = {
        "a": np.array([6.0, -4.0]),  # |offset| 7.2 mm
        "b": np.array([-5.0, 3.0]),  # 5.8 mm
        "c": np.array([0.0, 8.0]),  # 8 mm
        "d": np.array([-7.0, -7.0]),  # 9.9 mm
    }
    pull = "needs pulling almost everywhere: the target is larger than the object and "
    pull += "the fingers can only push"
    S = Scenario
    rows = [
        # rectangular sponges, three aspect ratios
        S("sponge-heart", sp["sponge"], heart(88.0), target_rotation=np.radians(30.0)),
        S("sponge-heart-offset", sp["sponge"], heart(88.0), offset=off["a"], seed=1),
        S("sponge-narrower", sp["sponge"], rounded_rectangle(100.0, 50.0, 5.0), seed=2),
        S("sponge-diamond", sp["sponge"], diamond(92.0, 72.0), seed=3),
        S("sponge-circle", sp["sponge"], ellipse(37.0, 37.0), offset=off["b"], seed=4),
        S("sponge-kimia6", sp["sponge"], kimia_contour("trainimage6_5", 85.0), seed=5),
        S(
            "sponge-cross-ellipse-turned",
            sp["sponge"],
            ellipse(36.0, 50.0),
            target_rotation=np.radians(55.0),
            seed=6,
        ),
        S(
            "square-narrower-turned",
            sp["square"],
            rounded_rectangle(56.0, 80.0, 4.0),
            target_rotation=np.radians(40.0),
            seed=7,
        ),
        S("square-heart", sp["square"], heart(80.0), offset=off["c"], seed=8),
        S("square-diamond", sp["square"], diamond(84.0, 70.0), seed=9),
        S("square-kimia8", sp["square"], kimia_contour("trainimage8_1", 80.0), seed=10),
        S(
            "long-narrower",
            sp["long"],
            rounded_rectangle(110.0, 40.0, 5.0),
            offset=off["d"],
            seed=11,
        ),
        S("long-heart", sp["long"], heart(90.0), seed=12, target_rotation=np.radians(-25.0)),
        S("long-cross-ellipse", sp["long"], ellipse(42.0, 31.0), seed=13),
        S(
            "long-kimia2",
            sp["long"],
            kimia_contour("trainimage2_3", 95.0),
            offset=off["a"],
            seed=14,
        ),
        # round and oval foams
        S("round-heart", round_foam, heart(80.0), seed=15),
        S("round-cross-ellipse", round_foam, ellipse(30.0, 48.0), seed=16),
        S("round-diamond-offset", round_foam, diamond(80.0, 68.0), offset=off["b"], seed=17),
        S(
            "round-kimia6",
            round_foam,
            kimia_contour("trainimage6_1", 78.0),
            seed=18,
            target_rotation=np.radians(70.0),
        ),
        S("oval-cross-ellipse", oval, ellipse(40.0, 37.0), seed=19),
        S("oval-heart-offset", oval, heart(90.0), offset=off["c"], seed=20),
        S("oval-circle", oval, ellipse(36.0, 36.0), seed=21, target_rotation=np.radians(20.0)),
        # irregular blobs
        S("blob-a-circle", blob_a, ellipse(36.0, 36.0), seed=22),
        S("blob-a-heart-offset", blob_a, heart(78.0), offset=off["d"], seed=23),
        S(
            "blob-b-diamond",
            blob_b,
            diamond(76.0, 64.0),
            seed=24,
            target_rotation=np.radians(-40.0),
        ),
        S("blob-b-narrower", blob_b, rounded_rectangle(80.0, 52.0, 5.0), seed=25),
        # Kimia-99 silhouettes as objects
        S("kimia2-circle", kim["2_1"], ellipse(33.0, 33.0), seed=26),
        S("kimia2-heart-offset", kim["2_1"], heart(82.0), offset=off["b"], seed=27),
        S(
            "kimia6-cross-ellipse",
            kim["6_7"],
            ellipse(34.0, 44.0),
            seed=28,
            target_rotation=np.radians(35.0),
        ),
        S("kimia6-kimia2", kim["6_7"], kimia_contour("trainimage2_5", 80.0), seed=29),
        S("kimia8-diamond-offset", kim["8_5"], diamond(76.0, 64.0), offset=off["a"], seed=30),
        S(
            "kimia2b-narrower",
            kim["2_7"],
            rounded_rectangle(70.0, 56.0, 5.0),
            seed=31,
            target_rotation=np.radians(-60.0),
        ),
        S(
            "kimia2b-kimia8-offset",
            kim["2_7"],
            kimia_contour("trainimage8_10", 82.0),
            offset=off["c"],
            seed=32,
        ),
        # targets larger than the object almost everywhere: pulling needed
        S("sponge-grow", sp["sponge"], rounded_rectangle(124.0, 90.0, 8.0), seed=33, expect=pull),
        S(
            "round-grow-offset",
            round_foam,
            ellipse(54.0, 52.0),
            offset=off["a"],
            seed=34,
            expect=pull,
        ),
        S("square-grow-circle", sp["square"], ellipse(58.0, 58.0), seed=35, expect=pull),
    ]
    names = [s.name for s in rows]
    if len(set(names)) != len(names):  # a guard on the table above
        raise RuntimeError("scenario names of the default suite must be unique")
    return rows


@cache
def _suite(name: str) -> tuple[Scenario, ...]:
    default = _build_default()
    if name == "default":
        return tuple(default)
    by_name = {s.name: s for s in default}
    return tuple(by_name[n] for n in QUICK)


def suite(name: str = "default") -> list[Scenario]:
    """The scenarios of a suite, in a fixed order.

    Parameters
    ----------
    name : {"default", "quick"}

    Returns
    -------
    list of Scenario
        The same objects on every call in a process (frames and tasks are cached).

    Raises
    ------
    ValueError
        For an unknown suite.
    """
    if name not in SUITES:
        raise ValueError(f"suite must be one of {SUITES}, received {name!r}")
    return list(_suite(name))


def scenario(suite_name: str, name: str) -> Scenario:
    """One scenario of a suite by name.

    Parameters
    ----------
    suite_name : {"default", "quick"}
    name : str

    Returns
    -------
    Scenario

    Raises
    ------
    ValueError
        For an unknown suite or scenario.
    """
    for scn in suite(suite_name):
        if scn.name == name:
            return scn
    raise ValueError(f"no scenario {name!r} in the {suite_name!r} suite")
