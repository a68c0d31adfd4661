"""Quality triangle meshes of a planar object from its contour (the ``triangle`` package).

The contour is resampled at the target edge length and its points become the boundary
nodes, in order (Shewchuk's Triangle with the ``Y`` switch never splits a boundary
segment), so the boundary of the mesh *is* the contour, counter-clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import triangle

from planner.geometry import check_contour, resample, signed_area

__all__ = ["SpongeMesh", "mesh_contour"]


@dataclass(frozen=True, eq=False)
class SpongeMesh:
    """A linear triangle mesh of an object, reference configuration.

    Attributes
    ----------
    nodes : ndarray, shape (n, 2)
        Node coordinates, mm.
    triangles : ndarray, shape (m, 3)
        Node indices of each triangle, counter-clockwise (positive area).
    boundary : ndarray, shape (b,)
        Indices of the boundary nodes in counter-clockwise order around the object.
    size : float
        Target edge length the mesh was made with, mm.
    """

    nodes: np.ndarray
    triangles: np.ndarray
    boundary: np.ndarray
    size: float

    @property
    def areas(self) -> np.ndarray:
        """Signed areas (m,) of the triangles, mm^2."""
        return triangle_areas(self.nodes, self.triangles)


def triangle_areas(nodes: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed areas of triangles (positive when counter-clockwise).

    Parameters
    ----------
    nodes : ndarray, shape (n, 2)
        Node coordinates.
    triangles : ndarray, shape (m, 3)
        Node indices.

    Returns
    -------
    ndarray, shape (m,)
        Signed areas, in the squared unit of ``nodes``.
    """
    a, b, c = nodes[triangles[:, 0]], nodes[triangles[:, 1]], nodes[triangles[:, 2]]
    return 0.5 * (
        (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    )


def mesh_contour(
    contour: np.ndarray,
    size: float = 4.0,
    *,
    min_angle: float = 30.0,
    max_nodes: int | None = None,
) -> SpongeMesh:
    """Mesh the inside of a closed contour with quality triangles.

    Parameters
    ----------
    contour : array_like, shape (N, 2)
        Closed, simple contour in mm (either orientation; stored counter-clockwise).
    size : float
        Target edge length, mm: the contour is resampled at this spacing and interior
        triangles are limited to the area of an equilateral triangle of that edge.
    min_angle : float
        Smallest triangle angle, degrees (Triangle's ``q`` switch; at most 34).
    max_nodes : int, optional
        Refuse a mesh of more nodes (no bound if None). The size is refused before
        meshing when even the fewest nodes its area and boundary allow exceed the bound
        (every triangle at most the area limit: ``n >= (A / a_max + b + 2) / 2``), and
        after meshing when the mesh has more.

    Returns
    -------
    SpongeMesh
        Nodes, triangles and the ordered boundary node indices.

    Raises
    ------
    ValueError
        For a bad contour, a non-positive size, a size too large for the object (fewer
        than 8 boundary points), a minimum angle outside (0, 34] degrees, or a mesh of
        more than ``max_nodes`` nodes.
    """
    if not (math.isfinite(size) and size > 0.0):
        raise ValueError(f"size must be a positive edge length in mm, received {size}")
    if not (0.0 < min_angle <= 34.0):
        raise ValueError(f"min_angle must be in (0, 34] degrees, received {min_angle}")
    c = check_contour(contour, name="contour")
    perimeter = float(np.linalg.norm(np.roll(c, -1, axis=0) - c, axis=1).sum())
    n = int(round(perimeter / size))
    if n < 8:
        raise ValueError(
            f"size {size} mm is too large for an object of perimeter {perimeter:.1f} mm"
        )
    boundary = resample(c, n=n)
    b = boundary.shape[0]
    segments = np.column_stack([np.arange(b), (np.arange(b) + 1) % b])
    area = math.sqrt(3.0) / 4.0 * size * size
    if max_nodes is not None:  # Euler: a triangulation of b boundary nodes has 2n - b - 2 faces
        fewest = (abs(signed_area(boundary)) / area + b + 2) / 2
        _check_nodes(fewest, size, max_nodes, "at least ")
    out = triangle.triangulate(
        {"vertices": boundary, "segments": segments}, f"pq{min_angle:g}a{area:.6g}YQ"
    )
    nodes = np.ascontiguousarray(out["vertices"], dtype=np.float64)
    if max_nodes is not None:
        _check_nodes(nodes.shape[0], size, max_nodes, "")
    tris = np.ascontiguousarray(out["triangles"], dtype=np.int64)
    if not np.allclose(nodes[:b], boundary, rtol=0.0, atol=1e-12):
        raise ValueError("the mesher moved the boundary points (self-intersecting contour?)")
    signed = triangle_areas(nodes, tris)
    flip = signed < 0.0
    tris[flip] = tris[flip][:, [0, 2, 1]]
    return SpongeMesh(nodes=nodes, triangles=tris, boundary=np.arange(b), size=float(size))


def _check_nodes(nodes: float, size: float, max_nodes: int, qualifier: str) -> None:
    """Refuse a mesh of more than ``max_nodes`` nodes, naming a size that would do."""
    if nodes > max_nodes:
        # the node count goes as 1 / size^2: the size that gives about max_nodes
        least = size * math.sqrt(nodes / max_nodes)
        raise ValueError(
            f"mesh_size {size:g} mm would mesh the object with {qualifier}{nodes:.0f} nodes, "
            f"more than the bound of {max_nodes}; use a mesh_size "
            + (f"well above {least:.2g} mm" if qualifier else f"of at least about {least:.2g} mm")
        )
