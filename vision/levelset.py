"""The fast two-cycle level set of Shi and Karl (2008), vectorised with numpy.

Y. Shi and W. C. Karl, "A real-time algorithm for the approximation of level-set-based
curve evolution", IEEE Trans. Image Processing 17(5), 2008; used on log-polar images by
the paper's reference [19] (paper III-C).

The level-set function takes only four values, ``phi in {-3, -1, 1, 3}``: interior,
inner boundary ``Lin``, outer boundary ``Lout`` and exterior. The curve moves by whole
pixels: *switch-in* moves a point of ``Lout`` into ``Lin`` (and its exterior neighbours
into ``Lout``), *switch-out* does the opposite; after each switch, points of ``Lin`` with
no exterior neighbour become interior and points of ``Lout`` with no interior neighbour
become exterior. Cycle one moves the curve by the data speed: here region competition
between colour models of the inside and the outside (mean and covariance), updated as
pixels switch: the speed at a pixel is the Fisher linear discriminant of its colour, the
vector form of the Chan-Vese speed with the pooled covariance as metric, which is zero
half-way between the two mean colours (where a blurred edge has its midpoint, so the
boundary does not drift toward the broader region). Cycle two smooths the curve by the
sign of a Gaussian-filtered ``phi`` at the list points. The evolution stops when an
iteration of cycle one finds no point to switch (Shi and Karl's stopping rule), after a
last smoothing cycle, or after ``max_iter`` cycle-one iterations in all. An evolution that
comes back to an earlier state never stops by the rule (the data and the smoothing take
turns over a few boundary pixels); from its first repeat it is periodic, so the periods
that would only repeat it again are skipped: the same curve as ``max_iter`` iterations
(and the same Gaussian models up to the round-off of the sums the skipped periods would
have added and removed), found two periods after the cycle starts.

Every switch of one cycle is applied to all list points at once (numpy), which is the
parallel form of the sequential scan of the paper.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from planner.validation import check_count, check_positive

__all__ = ["LevelSetResult", "RegionModel", "discriminant", "fast_level_set", "region_models"]

# frozen cells (image border, samples outside the image) hold +-4: they act as exterior /
# interior neighbours but never enter a list
_FROZEN_OUT = np.int8(4)
_FROZEN_IN = np.int8(-4)
# the 4-neighbour cross (with its centre), for the initial lists
_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
# phi (-4 .. 4) clipped to [-3, 3], as float64, indexed by phi itself (negative from the end)
_CLIPPED_PHI = np.array([0.0, 1.0, 2.0, 3.0, 3.0, -3.0, -3.0, -2.0, -1.0])


@dataclass(frozen=True)
class RegionModel:
    """Gaussian colour model of one region.

    Attributes
    ----------
    mean : ndarray, shape (C,)
        Mean feature vector.
    cov : ndarray, shape (C, C)
        Covariance (with the variance floor added).
    count : int
        Number of pixels in the region.
    """

    mean: np.ndarray
    cov: np.ndarray
    count: int


@dataclass(frozen=True)
class LevelSetResult:
    """Outcome of :func:`fast_level_set`.

    Attributes
    ----------
    inside : ndarray of bool, shape (H, W)
        Final interior (``phi < 0``).
    phi : ndarray of int8, shape (H, W)
        Final level-set function, values in {-3, -1, 1, 3}.
    lin, lout : ndarray of int, shape (K, 2)
        Inner and outer boundary lists as pixel ``(x, y) = (column, row)``.
    iterations : int
        Cycle-one iterations run, counting those skipped as repeats of a limit cycle
        (:func:`fast_level_set`): the count ``max_iter`` bounds.
    converged : bool
        Whether the stopping rule was met before ``max_iter`` (not for a limit cycle,
        which runs to ``max_iter``).
    inside_model, outside_model : RegionModel or None
        Final colour models of the two regions (None when a fixed-speed run was asked
        for none, ``final_models=False``).
    separation : float
        Distance between the two means in units of the pooled standard deviation
        (Mahalanobis); small values mean there is no object to separate (NaN without
        the models).
    """

    inside: np.ndarray
    phi: np.ndarray
    lin: np.ndarray
    lout: np.ndarray
    iterations: int
    converged: bool
    inside_model: RegionModel | None
    outside_model: RegionModel | None
    separation: float


class _Grid:
    """Padded flat grid with 4-neighbour offsets; rows optionally periodic."""

    def __init__(self, shape: tuple[int, int], pad: int, periodic_rows: bool):
        h, w = shape
        self.h, self.w, self.pad = h, w, pad
        self.hp, self.wp = h + 2 * pad, w + 2 * pad
        self.size = self.hp * self.wp
        self.offsets = np.array([-1, 1, -self.wp, self.wp], dtype=np.int64)
        if periodic_rows:
            rows = (np.arange(self.hp) - pad) % h + pad
            idx = rows[:, None] * self.wp + np.arange(self.wp)[None, :]
            self.canon: np.ndarray | None = idx.ravel().astype(np.int64)
        else:
            self.canon = None
        interior = np.zeros((self.hp, self.wp), dtype=bool)
        interior[pad : pad + h, pad : pad + w] = True
        self.interior = interior.ravel()

    def neighbours(self, idx: np.ndarray) -> np.ndarray:
        """4-neighbour indices, shape (4, len(idx))."""
        nb = idx[None, :] + self.offsets[:, None]
        return nb if self.canon is None else self.canon[nb]

    def window(self, idx: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        nb = idx[None, :] + offsets[:, None]
        return nb if self.canon is None else self.canon[nb]

    def pad_array(self, values: np.ndarray, fill) -> np.ndarray:
        out = np.full((self.hp, self.wp) + values.shape[2:], fill, dtype=values.dtype)
        p = self.pad
        out[p : p + self.h, p : p + self.w] = values
        return out

    def unpad(self, flat: np.ndarray) -> np.ndarray:
        """The interior cells of a padded array (flat or (hp, wp), contiguous): a view,
        so writing into it writes the array."""
        p = self.pad
        return flat.reshape(self.hp, self.wp)[p : p + self.h, p : p + self.w]

    def xy(self, idx: np.ndarray) -> np.ndarray:
        r, c = np.divmod(idx, self.wp)
        return np.column_stack([c - self.pad, r - self.pad])


def _region_model(n, s, ss, floor: np.ndarray) -> RegionModel:
    """Gaussian model from a pixel count, feature sum and sum of outer products."""
    n_eff = max(n, 1)
    mean = s / n_eff
    cov = ss / n_eff - mean[:, None] * mean[None, :]  # np.outer's product, fewer layers
    return RegionModel(mean=mean, cov=0.5 * (cov + cov.T) + floor, count=int(n))


#: The fixed-speed mode's final models read every s-th row and column of a grid of more
#: valid pixels than this, ``s = ceil(sqrt(pixels / FINAL_MODEL_PIXELS))``.
FINAL_MODEL_PIXELS = 40_000


def _final_models(
    feats: np.ndarray, inside: np.ndarray, ok: np.ndarray, variance_floor: float
) -> tuple[RegionModel, RegionModel, float]:
    """The two regions' Gaussian models computed once, from the final interior (the
    fixed-speed mode, where no data term needs them while the curve moves); on a
    regular subsample of a large grid (:data:`FINAL_MODEL_PIXELS`)."""
    c = feats.shape[2]
    step = max(1, math.ceil(math.sqrt(np.count_nonzero(ok) / FINAL_MODEL_PIXELS)))
    sub, ins, valid = feats[::step, ::step], inside[::step, ::step], ok[::step, ::step]
    floor = variance_floor * np.eye(c)
    flat = sub.reshape(-1, c)
    models = []
    for region in (ins & valid, ~ins & valid):
        x = flat[region.ravel()].astype(np.float64)
        n = x.shape[0]
        models.append(_region_model(n, np.ones(n) @ x, x.T @ x, floor))
    return models[0], models[1], discriminant(*models)[1]


def region_models(
    features: np.ndarray, inside: np.ndarray, valid: np.ndarray, *, variance_floor: float = 1.0
) -> tuple[RegionModel, RegionModel, float]:
    """The Gaussian models that a fixed-speed :func:`fast_level_set` returns, from its
    final interior.

    Parameters
    ----------
    features : ndarray, shape (H, W, C)
        The level set's features.
    inside : ndarray of bool, shape (H, W)
        Its final interior (``LevelSetResult.inside``).
    valid : ndarray of bool, shape (H, W)
        The pixels it modelled: its ``valid`` less its ``held_inside``.
    variance_floor : float
        As in :func:`fast_level_set`.

    Returns
    -------
    inside_model, outside_model : RegionModel
    separation : float
        As in :class:`LevelSetResult` (for ``final_models=False`` runs, computed later).
    """
    feats, ins, ok = _check_level_set_input(features, inside, valid)
    check_positive("variance_floor", variance_floor, allow_zero=True)
    return _final_models(feats, ins, ok, variance_floor)


class _Regions:
    """Running sums of the inside region; the outside is the total minus the inside."""

    def __init__(self, feats: np.ndarray, inside_idx: np.ndarray, valid_idx: np.ndarray, floor):
        self.feats = feats
        self.floor = floor * np.eye(feats.shape[1])
        x = feats[valid_idx]
        self.n_tot = x.shape[0]
        self.s_tot = x.sum(axis=0)
        self.ss_tot = x.T @ x
        xi = feats[inside_idx]
        self.n_in = xi.shape[0]
        self.s_in = xi.sum(axis=0)
        self.ss_in = xi.T @ xi
        self.refresh()

    def move(self, idx: np.ndarray, sign: int) -> None:
        if idx.size == 0:
            return
        x = self.feats[idx]
        self.n_in += sign * x.shape[0]
        self.s_in = self.s_in + sign * x.sum(axis=0)
        self.ss_in = self.ss_in + sign * (x.T @ x)

    def refresh(self) -> None:
        self.inside = _region_model(self.n_in, self.s_in, self.ss_in, self.floor)
        self.outside = _region_model(
            self.n_tot - self.n_in, self.s_tot - self.s_in, self.ss_tot - self.ss_in, self.floor
        )
        self.direction, self.separation = discriminant(self.inside, self.outside)
        self.midpoint = 0.5 * (self.inside.mean + self.outside.mean)

    def speed(self, idx: np.ndarray) -> np.ndarray:
        """Linear discriminant of the two models: > 0 where a pixel belongs inside."""
        return (self.feats[idx] - self.midpoint) @ self.direction


def discriminant(inside: RegionModel, outside: RegionModel) -> tuple[np.ndarray, float]:
    """Fisher direction separating two colour models and their Mahalanobis distance.

    Parameters
    ----------
    inside, outside : RegionModel
        The two Gaussian models.

    Returns
    -------
    direction : ndarray, shape (C,)
        ``w = S^-1 (mu_in - mu_out)`` with ``S`` the mean of the two covariances; the
        speed ``w . (x - (mu_in + mu_out) / 2)`` is positive on the inside's side and
        zero half-way between the means, where a blurred edge has its midpoint.
    separation : float
        ``sqrt((mu_in - mu_out) . w)``, the distance of the means in pooled standard
        deviations.
    """
    diff = inside.mean - outside.mean
    direction = np.linalg.solve(0.5 * (inside.cov + outside.cov), diff)
    return direction, float(np.sqrt(max(float(diff @ direction), 0.0)))


def _gaussian_offsets(grid: _Grid, radius: int, sigma: float):
    d = np.arange(-radius, radius + 1)
    dy, dx = np.meshgrid(d, d, indexing="ij")
    weights = np.exp(-(dx**2 + dy**2) / (2.0 * sigma * sigma)).ravel()
    offsets = (dy * grid.wp + dx).ravel().astype(np.int64)
    return offsets, weights / weights.sum()


def _sorted_unique(values: np.ndarray) -> np.ndarray:
    """``np.unique`` of a 1-D integer array (sorted), without its general-case layers
    (the level set calls it twice per cycle on a few points)."""
    v = np.sort(values)
    if v.size < 2:
        return v
    first = np.empty(v.size, dtype=bool)
    first[0] = True
    np.not_equal(v[1:], v[:-1], out=first[1:])
    return v[first]


class _FastLevelSet:
    """The two lists and the switch / clean operations of Shi and Karl."""

    def __init__(self, grid: _Grid, phi: np.ndarray):
        self.grid = grid
        self.phi = phi
        # the padding holds the wrapped rows' values (periodic) or frozen cells, so every
        # interior cell's four neighbours lie in the padded array: a cell has a neighbour
        # of a sign where the dilation of that sign's cells by the 4-neighbour cross
        # covers it (the cell itself, of the other sign, adds nothing)
        grid2d = phi.reshape(grid.hp, grid.wp)
        own = grid.unpad(phi)
        lin = np.zeros(grid.size, dtype=bool)
        lout = np.zeros(grid.size, dtype=bool)
        for lst, sign, near in ((lin, -3, grid2d > 0), (lout, 3, grid2d < 0)):
            touched = grid.unpad(cv2.dilate(near.view(np.uint8), _CROSS))
            grid.unpad(lst)[...] = (own == sign) & touched.view(bool)
        self.lin = np.flatnonzero(lin)
        self.lout = np.flatnonzero(lout)
        phi[self.lin] = -1
        phi[self.lout] = 1

    def switch_in(self, keep: np.ndarray) -> np.ndarray:
        """Move ``lout[~keep]`` into ``lin``; returns the moved indices."""
        phi, grid = self.phi, self.grid
        moved = self.lout[~keep]
        if moved.size == 0:
            return moved
        phi[moved] = -1
        nb = grid.neighbours(moved).ravel()
        new = _sorted_unique(nb[phi[nb] == 3])
        phi[new] = 1
        self.lout = np.concatenate([self.lout[keep], new])
        self.lin = np.concatenate([self.lin, moved])
        return moved

    def switch_out(self, keep: np.ndarray) -> np.ndarray:
        """Move ``lin[~keep]`` into ``lout``; returns the moved indices."""
        phi, grid = self.phi, self.grid
        moved = self.lin[~keep]
        if moved.size == 0:
            return moved
        phi[moved] = 1
        nb = grid.neighbours(moved).ravel()
        new = _sorted_unique(nb[phi[nb] == -3])
        phi[new] = -1
        self.lin = np.concatenate([self.lin[keep], new])
        self.lout = np.concatenate([self.lout, moved])
        return moved

    def clean_lin(self) -> None:
        """Points of ``lin`` without an exterior neighbour become interior."""
        if self.lin.size == 0:
            return
        boundary = (self.phi[self.grid.neighbours(self.lin)] > 0).any(axis=0)
        self.phi[self.lin[~boundary]] = -3
        self.lin = self.lin[boundary]

    def clean_lout(self) -> None:
        """Points of ``lout`` without an interior neighbour become exterior."""
        if self.lout.size == 0:
            return
        boundary = (self.phi[self.grid.neighbours(self.lout)] < 0).any(axis=0)
        self.phi[self.lout[~boundary]] = 3
        self.lout = self.lout[boundary]


def _check_level_set_input(
    features: np.ndarray, initial: np.ndarray, valid: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Features as (H, W, C), the initial interior and the valid mask as (H, W) bool."""
    feats = np.asarray(features)
    if feats.ndim == 2:
        feats = feats[..., None]
    init = np.asarray(initial, dtype=bool)
    if feats.ndim != 3 or init.shape != feats.shape[:2]:
        raise ValueError(
            f"features must be (H, W, C) and initial (H, W), received {feats.shape} "
            f"and {init.shape}"
        )
    h, w = init.shape
    if h < 1 or w < 1:
        raise ValueError(f"the level set needs a non-empty grid, received {init.shape}")
    if feats.dtype.kind not in "biuf" or (feats.dtype.kind == "f" and not np.isfinite(feats).all()):
        raise ValueError(
            f"features must be finite real numbers, received dtype {feats.dtype}"
            + (" with NaN or infinite values" if feats.dtype.kind == "f" else "")
        )
    ok = np.ones((h, w), dtype=bool) if valid is None else np.asarray(valid, dtype=bool)
    if ok.shape != (h, w):
        raise ValueError(f"valid must have shape {(h, w)}, received {ok.shape}")
    return feats, init, ok


def _initial_phi(
    grid: _Grid,
    init: np.ndarray,
    ok: np.ndarray,
    inside_left: bool,
    held: np.ndarray | None = None,
) -> np.ndarray:
    """The flat, padded level-set function: -3 inside, 3 outside, frozen where not valid
    (exterior) or held (interior)."""
    phi = np.full(grid.size, _FROZEN_OUT, dtype=np.int8)
    phi2d = grid.unpad(phi)  # the interior cells, a view
    # -3 inside, 3 outside (the multiply casts the booleans to 0 / 1, whatever their bytes)
    np.subtract(np.int8(3), np.multiply(init, np.int8(6), dtype=np.int8), out=phi2d)
    phi2d[~ok] = _FROZEN_OUT
    if held is not None:
        phi2d[held] = _FROZEN_IN
    if inside_left:
        phi.reshape(grid.hp, grid.wp)[:, : grid.pad] = _FROZEN_IN
    if grid.canon is not None:
        phi = phi[grid.canon]  # pad rows mirror the wrapped rows (read through canon)
    return phi


class _CycleWatch:
    """Finds the outer iterations that would only go round a limit cycle again.

    The state of the evolution after an outer iteration (``n_data`` cycle-one and then
    the cycle-two iterations) is ``phi`` alone: the lists are its cells of value -1 and 1,
    a fixed speed is a function of the pixel and the Gaussian models are sums over its
    interior. So when ``phi`` equals its value after an earlier outer iteration (the two
    cycles fighting over a few boundary pixels: neither converges), the evolution is
    periodic from there, of period ``p`` outer iterations, and of the ``q`` full outer
    iterations still to run, ``q - q mod p`` bring it back to this state.

    States are compared in two steps, so that a curve that keeps moving costs only a look
    at its lists: a fingerprint of the lists (their lengths and index sums), and only for
    a state whose fingerprint was seen before, a 128-bit BLAKE2 digest of the whole of
    ``phi`` (a match of digests is taken as equal states). A cycle is therefore found two
    periods after it starts (its first repeat of a fingerprint records the digest that
    the second repeat matches). Memory: a few dozen bytes per outer iteration.
    """

    def __init__(self) -> None:
        self.fingerprints: set[tuple[int, int, int, int]] = set()
        self.digests: dict[bytes, int] = {}

    def skip(self, ls: _FastLevelSet, outer: int, left: int, n_data: int) -> int:
        """Outer iterations to skip after the ``outer``-th (0 while no state repeats),
        ``left`` cycle-one iterations being left before ``max_iter``; records the state."""
        lin, lout = ls.lin, ls.lout
        mark = (lin.size, lout.size, int(lin.sum()), int(lout.sum()))
        if mark not in self.fingerprints:
            self.fingerprints.add(mark)
            return 0
        key = hashlib.blake2b(ls.phi, digest_size=16).digest()
        first = self.digests.setdefault(key, outer)
        if first == outer:
            return 0
        q = left // n_data
        return q - q % (outer - first)


def _cycle(
    ls: _FastLevelSet,
    regions: _Regions,
    *,
    outside_stays: Callable[[np.ndarray], np.ndarray],
    inside_stays: Callable[[np.ndarray], np.ndarray],
) -> bool:
    """One iteration of either cycle: switch in, clean, switch out, clean.

    ``outside_stays(lout)`` says which points of ``Lout`` stay out (the others switch in),
    then ``inside_stays(lin)``, evaluated on the updated ``Lin``, which points of ``Lin``
    stay in. Cycle one passes the data speed, cycle two the smoothed level set. Returns
    whether any point moved.
    """
    # a clean only has work after its switch moved points: the initial lists meet their
    # rules (Lin points have an exterior neighbour, Lout points an interior one), the
    # points a switch adds are neighbours of the points it moved, so they meet theirs at
    # once, and the other list's switch and clean only turn cells toward the opposite
    # sign (a Lin point never loses an exterior neighbour to a switch-out or a clean of
    # Lout, nor a Lout point an interior one to a switch-in or a clean of Lin)
    moved_in = ls.switch_in(outside_stays(ls.lout))
    if moved_in.size:
        regions.move(moved_in, +1)
        ls.clean_lin()
    moved_out = ls.switch_out(inside_stays(ls.lin))
    if moved_out.size:
        regions.move(moved_out, -1)
        ls.clean_lout()
    return moved_in.size > 0 or moved_out.size > 0


class _NoRegions:
    """Stand-in for :class:`_Regions` while a fixed speed drives the curve: the Gaussian
    models are computed once at the end (:func:`_final_models`), not on every switch."""

    def move(self, idx: np.ndarray, sign: int) -> None:
        """Nothing to update."""

    def refresh(self) -> None:
        """Nothing to update."""


def _fixed_speed(grid: _Grid, speed, shape: tuple[int, int]):
    """Look-up of a given speed image at flat grid indices (0 on the padding)."""
    sp = np.asarray(speed, dtype=np.float64)
    if sp.shape != shape or not np.all(np.isfinite(sp)):
        raise ValueError(f"speed must be a finite array of shape {shape}, received {sp.shape}")
    flat = grid.pad_array(sp, 0.0).ravel()
    if grid.canon is not None:
        flat = flat[grid.canon]
    return flat.__getitem__


class _LazySpeed:
    """A speed function evaluated where the curve goes, tile by tile, and remembered.

    Looking up list points whose tile (``tile`` x ``tile`` pixels) has not been
    evaluated calls ``fn(rows, cols)`` once on every pixel of those tiles; the values are
    kept for the rest of the evolution. The curve visits a band around its path, so a
    speed that is costly per pixel (a mixture's log ratio) is evaluated on that band only.
    """

    def __init__(self, grid: _Grid, fn: Callable[[np.ndarray, np.ndarray], np.ndarray], tile):
        self.grid, self.fn, self.tile = grid, fn, int(tile)
        self.values = np.full(grid.size, np.nan)  # NaN: not evaluated yet
        self.tiles_w = -(-grid.w // self.tile)
        self.done = np.zeros(-(-grid.h // self.tile) * self.tiles_w, dtype=bool)
        d = np.arange(self.tile)
        self.dy, self.dx = (v.ravel() for v in np.meshgrid(d, d, indexing="ij"))

    def __call__(self, idx: np.ndarray) -> np.ndarray:
        vals = self.values[idx]
        missing = np.isnan(vals)
        if missing.any():
            self._evaluate(idx[missing])
            vals = self.values[idx]
        return vals

    def _evaluate(self, idx: np.ndarray) -> None:
        g, t = self.grid, self.tile
        r, c = np.divmod(idx, g.wp)
        tiles = _sorted_unique((r - g.pad) // t * self.tiles_w + (c - g.pad) // t)
        tiles = tiles[~self.done[tiles]]
        self.done[tiles] = True
        ty, tx = np.divmod(tiles, self.tiles_w)
        rows = (ty[:, None] * t + self.dy[None, :]).ravel()
        cols = (tx[:, None] * t + self.dx[None, :]).ravel()
        keep = (rows < g.h) & (cols < g.w)
        rows, cols = rows[keep], cols[keep]
        vals = np.asarray(self.fn(rows, cols), dtype=np.float64)
        if vals.shape != rows.shape or not np.all(np.isfinite(vals)):
            raise ValueError(
                f"the speed function must return {rows.size} finite values, received "
                f"shape {vals.shape}"
            )
        flat = (rows + g.pad) * g.wp + cols + g.pad
        self.values[flat] = vals


def fast_level_set(
    features: np.ndarray,
    initial: np.ndarray,
    *,
    valid: np.ndarray | None = None,
    periodic_rows: bool = False,
    inside_left: bool = False,
    max_iter: int = 200,
    n_data: int = 10,
    n_smooth: int = 2,
    smooth_radius: int = 1,
    smooth_sigma: float = 1.0,
    variance_floor: float = 1.0,
    speed: np.ndarray | Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    speed_tile: int = 8,
    held_inside: np.ndarray | None = None,
    final_models: bool = True,
) -> LevelSetResult:
    """Evolve a curve by the fast two-cycle level set (Shi and Karl 2008).

    Parameters
    ----------
    features : ndarray, shape (H, W, C) or (H, W)
        Per-pixel feature vectors (colour channels), any real dtype, finite.
    initial : ndarray of bool, shape (H, W)
        Initial interior.
    valid : ndarray of bool, shape (H, W), optional
        Pixels that take part; the others are frozen exterior and left out of the
        colour models (log-polar samples outside the image).
    periodic_rows : bool
        Whether row 0 and row H-1 are neighbours (the angle axis of a log-polar image).
    inside_left : bool
        Whether the column left of column 0 is frozen interior (the focal point of a
        log-polar image); otherwise every border is frozen exterior.
    max_iter : int
        Maximum number of cycle-one iterations in all.
    n_data : int
        Cycle-one iterations (data speed) per outer iteration, ``N_a`` of Shi and Karl.
    n_smooth : int
        Cycle-two iterations (smoothing) per outer iteration, ``N_g``.
    smooth_radius : int
        Half-width of the Gaussian window of cycle two, in pixels (window ``2r + 1``), at
        most the grid's larger side.
    smooth_sigma : float
        Standard deviation of that Gaussian, in pixels, finite and > 0.
    variance_floor : float
        Added to the diagonal of each region's covariance, in squared feature units,
        finite and >= 0.
    speed : ndarray, shape (H, W), or callable, optional
        A fixed data speed for cycle one, > 0 where a pixel belongs inside (the log
        ratio of richer region models, :mod:`vision.appearance`), in place of the
        Fisher speed of the two Gaussian models. Either an image, or a function
        ``speed(rows, cols) -> values`` of integer pixel coordinates (1-D arrays)
        returning one finite value per pixel: it is called only for the tiles of
        ``speed_tile`` x ``speed_tile`` pixels the curve's lists reach, once per tile,
        so a speed costly per pixel is paid on the band the curve sweeps, not on the
        whole grid. With a fixed speed, the two Gaussian models (``inside_model``,
        ``outside_model``, ``separation``, used by the sub-pixel step) are computed
        once, from the final regions. Cycle two is unchanged.
    speed_tile : int
        Tile side of a callable speed's evaluation, pixels (>= 1).
    held_inside : ndarray of bool, shape (H, W), optional
        Valid pixels held interior: they never join a list and, like the pixels outside
        ``valid``, are left out of the colour models (the deep interior of an object
        whose contour may only move within a band). Only with a fixed ``speed``.
    final_models : bool
        With a fixed ``speed``: whether to compute the two Gaussian models of the final
        regions. False, for a caller that does not read them (a round whose result only
        seeds the next): ``inside_model`` and ``outside_model`` are then None and
        ``separation`` NaN. Ignored without a fixed speed (the models drive the curve).

    Returns
    -------
    LevelSetResult
        Final interior, lists, iteration count and the two colour models.

    Raises
    ------
    ValueError
        For mismatched shapes, NaN or infinite features, a ``smooth_sigma`` that is not
        finite and > 0, a ``variance_floor`` that is not finite and >= 0, or another
        option out of range.
    """
    feats, init, ok = _check_level_set_input(features, initial, valid)
    check_positive("smooth_sigma (px)", smooth_sigma)  # 0 divided by zero and ran on
    check_positive("variance_floor", variance_floor, allow_zero=True)
    max_iter = check_count("max_iter", max_iter, 1)
    n_data = check_count("n_data", n_data, 1)
    n_smooth = check_count("n_smooth", n_smooth, 0)
    # a window wider than the grid reads only padding beyond it
    smooth_radius = check_count("smooth_radius (px)", smooth_radius, 1, most=max(init.shape))
    speed_tile = check_count("speed_tile (px)", speed_tile, 1)
    held = None
    if held_inside is not None:
        held = np.asarray(held_inside, dtype=bool)
        if speed is None or held.shape != init.shape:
            raise ValueError(
                f"held_inside needs a fixed speed and shape {init.shape}, received {held.shape}"
            )
        held = held & ok
        ok = ok & ~held
    grid = _Grid(init.shape, smooth_radius, periodic_rows)
    phi = _initial_phi(grid, init, ok, inside_left, held)
    regions: _Regions | _NoRegions
    if speed is None:
        feat_flat = grid.pad_array(feats.astype(np.float64, copy=False), 0.0)
        feat_flat = feat_flat.reshape(grid.size, -1)
        valid_idx = np.flatnonzero(grid.interior & (np.abs(phi) == 3))
        regions = _Regions(feat_flat, valid_idx[phi[valid_idx] < 0], valid_idx, variance_floor)
        data_speed = regions.speed
    else:
        regions = _NoRegions()
        data_speed = (
            _LazySpeed(grid, speed, speed_tile)
            if callable(speed)
            else _fixed_speed(grid, speed, init.shape)
        )
    ls = _FastLevelSet(grid, phi)
    win_offsets, win_weights = _gaussian_offsets(grid, smooth_radius, smooth_sigma)

    def smoothed(idx: np.ndarray) -> np.ndarray:
        # phi clipped to [-3, 3] as float64, by look-up (negative values index from the end)
        vals = _CLIPPED_PHI[phi[grid.window(idx, win_offsets)]]
        return win_weights @ vals

    iterations = 0
    converged = False
    watch: _CycleWatch | None = _CycleWatch()  # the states after each outer iteration
    outer = 0
    while iterations < max_iter and not converged:
        if watch is not None:
            skipped = watch.skip(ls, outer, max_iter - iterations, n_data)
            if skipped:
                iterations += skipped * n_data
                watch = None  # the rest runs as it would have
                if iterations >= max_iter:
                    break
        outer += 1
        for _ in range(n_data):  # cycle one: the data speed
            iterations += 1
            moved = _cycle(
                ls,
                regions,
                outside_stays=lambda idx: data_speed(idx) <= 0.0,
                inside_stays=lambda idx: data_speed(idx) >= 0.0,
            )
            regions.refresh()
            if not moved:
                converged = True
                break
            if iterations >= max_iter:
                break
        for _ in range(n_smooth):  # cycle two: Gaussian smoothing of the level set
            _cycle(
                ls,
                regions,
                outside_stays=lambda idx: smoothed(idx) >= 0.0,
                inside_stays=lambda idx: smoothed(idx) <= 0.0,
            )
        regions.refresh()

    phi_img = np.clip(grid.unpad(phi), -3, 3).astype(np.int8)
    phi_img[~ok] = 3
    if held is not None:
        phi_img[held] = -3
    if isinstance(regions, _Regions):
        models = (regions.inside, regions.outside, regions.separation)
    elif not final_models:
        models = (None, None, float("nan"))
    else:
        models = _final_models(feats, phi_img < 0, ok, variance_floor)
    return LevelSetResult(
        inside=phi_img < 0,
        phi=phi_img,
        lin=grid.xy(ls.lin),
        lout=grid.xy(ls.lout),
        iterations=iterations,
        converged=converged,
        inside_model=models[0],
        outside_model=models[1],
        separation=models[2],
    )
