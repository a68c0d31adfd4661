"""Input validation shared by the planners, and the exception users can catch.

Every check raises :class:`PlannerError`, a subclass of ``ValueError`` (callers that
catch ``ValueError`` keep working), with a message that says what was expected and what
was received. Each returns the cleaned value.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import Any

import numpy as np

__all__ = ["PlannerError", "check_array", "check_choice", "check_count", "check_positive"]


class PlannerError(ValueError):
    """Malformed input to the planner (bad option, array shape, method name, ...).

    The ``shapegrasp`` command prints it on one line; "no grasp exists" is not an error
    but a :class:`planner.PlanResult` with ``best=None`` and a reason.
    """


def check_choice(
    name: str,
    value: object,
    choices: Collection[str],
    *,
    error: type[PlannerError] = PlannerError,
) -> str:
    """A string that must be one of ``choices``.

    Parameters
    ----------
    name : str
        Name of the option, for the message.
    value : object
        The value received.
    choices : collection of str
        Accepted values.
    error : type
        The :class:`PlannerError` subclass to raise (e.g. ``ForceClosureError``).

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    PlannerError
        When ``value`` is not one of ``choices``.
    """
    if not isinstance(value, str) or value not in choices:
        raise error(f"{name} must be one of {tuple(choices)}, received {value!r}")
    return value


def check_count(name: str, value: object, least: int) -> int:
    """An integer option of at least ``least`` (booleans refused).

    Parameters
    ----------
    name : str
        Name of the option, for the message.
    value : object
        The value received.
    least : int
        Smallest accepted value.

    Returns
    -------
    int

    Raises
    ------
    PlannerError
        When ``value`` is not an integer ``>= least``.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
        raise PlannerError(f"{name} must be an integer >= {least}, received {value!r}")
    return int(value)


def check_positive(name: str, value: object, *, allow_zero: bool = False) -> float:
    """A finite real number, positive (or non-negative with ``allow_zero``).

    Parameters
    ----------
    name : str
        Name of the option, for the message.
    value : object
        The value received.
    allow_zero : bool
        Whether 0 is accepted.

    Returns
    -------
    float

    Raises
    ------
    PlannerError
        When ``value`` is not a finite number ``> 0`` (``>= 0`` with ``allow_zero``).
    """
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise PlannerError(f"{name} must be a number, received {value!r}") from None
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise PlannerError(f"{name} must be finite and {bound}, received {value!r}")
    return x


def check_array(
    name: str, value: Any, shape: tuple[int | str, ...], *, finite: bool = True
) -> np.ndarray:
    """A float64 array of a given shape (a string matches any length on that axis).

    Parameters
    ----------
    name : str
        Name of the argument, for the message.
    value : array_like
        The value received.
    shape : tuple of int or str
        Expected shape; a string names an axis of any length, e.g. ``("K", 3, 2)`` for
        K grasps of three 2D contacts.
    finite : bool
        Whether every entry must be finite.

    Returns
    -------
    ndarray of float64
        A copy only when the input is not already a float64 array.

    Raises
    ------
    PlannerError
        For another number of axes, another length on a fixed axis, or a non-finite entry.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise PlannerError(f"{name} must be a numeric array, received {value!r}") from None
    expected = "(" + ", ".join(str(s) for s in shape) + ")"
    if arr.ndim != len(shape) or any(
        isinstance(s, int) and a != s for a, s in zip(arr.shape, shape, strict=True)
    ):
        raise PlannerError(f"{name} must have shape {expected}, received {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise PlannerError(f"{name} must be finite")
    return arr
