"""The timing helpers of the benchmarks (``shapegrasp bench``): one call, or a median."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np

__all__ = ["median_time", "timed"]

T = TypeVar("T")


def timed(fn: Callable[[], T]) -> tuple[float, T]:
    """Run ``fn`` once.

    Parameters
    ----------
    fn : callable
        Takes no argument.

    Returns
    -------
    seconds : float
        Wall-clock time of the call (``time.perf_counter``).
    result
        What ``fn`` returned.
    """
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def median_time(fn: Callable[[], T], repeats: int, *, warm_up: bool = True) -> tuple[float, T]:
    """Median wall-clock time of ``repeats`` calls of ``fn``.

    Parameters
    ----------
    fn : callable
        Takes no argument.
    repeats : int
        Timed calls (>= 1).
    warm_up : bool
        Whether to call ``fn`` once, untimed, first (caches, compiled problems).

    Returns
    -------
    seconds : float
        Median time of the timed calls.
    result
        What the warm-up call returned, or the last timed call without a warm-up.
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, received {repeats}")
    out = fn() if warm_up else None
    times = []
    for _ in range(repeats):
        seconds, last = timed(fn)
        times.append(seconds)
    return float(np.median(times)), (out if warm_up else last)
