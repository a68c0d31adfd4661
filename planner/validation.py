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

__all__ = [
    "PlannerError",
    "as_real_array",
    "check_array",
    "check_choice",
    "check_count",
    "check_flags",
    "check_positive",
    "check_real",
]


#: dtype kinds :func:`as_real_array` converts: integers, floats, and objects (checked
#: one by one against :data:`_NOT_NUMBERS`).
_NUMERIC_KINDS = "iufO"
_NOT_NUMBERS = (bool, np.bool_, str, bytes)


def check_flags(*, error: type[ValueError] = ValueError, **flags: object) -> None:
    """Yes / no options must be ``True`` or ``False`` (numpy's included): a string such as
    ``"no"`` is truthy, and 0 / 1 are easily a count meant elsewhere.

    Parameters
    ----------
    error : type
        The exception raised (a ``ValueError`` subclass).
    **flags
        The options by name.

    Raises
    ------
    ValueError
        ``error``, naming the first option that is not a boolean.
    """
    for name, value in flags.items():
        if not isinstance(value, (bool, np.bool_)):
            raise error(f"{name} must be True or False, received {value!r}")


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


def check_count(
    name: str,
    value: object,
    least: int,
    *,
    most: int | None = None,
    error: type[PlannerError] = PlannerError,
) -> int:
    """An integer option of at least ``least`` and at most ``most`` (booleans refused).

    Parameters
    ----------
    name : str
        Name of the option, for the message.
    value : object
        The value received.
    least : int
        Smallest accepted value.
    most : int, optional
        Largest accepted value (no bound if None).
    error : type
        The :class:`PlannerError` subclass to raise.

    Returns
    -------
    int

    Raises
    ------
    PlannerError
        When ``value`` is not an integer in ``[least, most]``.
    """
    bad = isinstance(value, bool) or not isinstance(value, (int, np.integer))
    if bad or value < least or (most is not None and value > most):
        bound = f">= {least}" if most is None else f"in [{least}, {most}]"
        raise error(f"{name} must be an integer {bound}, received {value!r}")
    return int(value)


def check_real(name: str, value: object, *, error: type[PlannerError] = PlannerError) -> float:
    """A finite real number of any sign (booleans and strings refused).

    Parameters
    ----------
    name : str
        Name of the option, for the message.
    value : object
        The value received.
    error : type
        The :class:`PlannerError` subclass to raise.

    Returns
    -------
    float

    Raises
    ------
    PlannerError
        When ``value`` is not a number, is NaN or infinite; booleans and strings are
        refused even where ``float`` would convert them (``float("1")``, ``float(True)``).
    """
    x = _number(name, value, error)
    if not math.isfinite(x):
        raise error(f"{name} must be finite, received {value!r}")
    return x


def check_positive(
    name: str,
    value: object,
    *,
    allow_zero: bool = False,
    error: type[PlannerError] = PlannerError,
) -> float:
    """A finite real number, positive (or non-negative with ``allow_zero``).

    Parameters
    ----------
    name : str
        Name of the option, for the message.
    value : object
        The value received.
    allow_zero : bool
        Whether 0 is accepted.
    error : type
        The :class:`PlannerError` subclass to raise (e.g. ``ForceClosureError``).

    Returns
    -------
    float

    Raises
    ------
    PlannerError
        When ``value`` is not a finite number ``> 0`` (``>= 0`` with ``allow_zero``);
        booleans and strings are refused even where ``float`` would convert them.
    """
    x = _number(name, value, error)
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise error(f"{name} must be finite and {bound}, received {value!r}")
    return x


def _number(name: str, value: object, error: type[PlannerError]) -> float:
    """``float(value)`` for a real number; booleans, strings and non-numbers refused."""
    if isinstance(value, _NOT_NUMBERS):
        raise error(f"{name} must be a number, received {value!r}")
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise error(f"{name} must be a number, received {value!r}") from None


def as_real_array(name: str, value: Any, *, copy: bool = False) -> np.ndarray:
    """``value`` as a float64 array; complex, non-numeric and ragged input refused.

    Parameters
    ----------
    name : str
        Name of the argument, for the message.
    value : array_like
        The value received.
    copy : bool
        Whether to always return a copy.

    Returns
    -------
    ndarray of float64

    Raises
    ------
    PlannerError
        For complex values (numpy would drop the imaginary part with only a warning),
        or values that are not numbers: booleans, strings (numpy would parse digits),
        dates and other non-numeric dtypes, which ``float64`` would silently convert.
    """
    try:
        raw = np.asarray(value)
        if np.iscomplexobj(raw):
            raise PlannerError(f"{name} must be real, received complex values")
        if raw.dtype.kind not in _NUMERIC_KINDS or (
            raw.dtype.kind == "O" and any(isinstance(v, _NOT_NUMBERS) for v in raw.flat)
        ):
            kind = raw.dtype if raw.dtype.kind != "O" else "objects that are not all numbers"
            raise PlannerError(f"{name} must be a numeric array, received {kind}")
        return np.array(raw, dtype=np.float64, copy=copy or None)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, PlannerError):
            raise
        raise PlannerError(f"{name} must be a numeric array, received {value!r}") from None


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
    arr = as_real_array(name, value)
    expected = "(" + ", ".join(str(s) for s in shape) + ")"
    if arr.ndim != len(shape) or any(
        isinstance(s, int) and a != s for a, s in zip(arr.shape, shape, strict=True)
    ):
        raise PlannerError(f"{name} must have shape {expected}, received {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise PlannerError(f"{name} must be finite")
    return arr
