"""Bounds of the experiments' integer options, shared by the functions that check them and
the command line that parses them (a module of its own, so that parsing does not import
the comparison)."""

from __future__ import annotations

__all__ = ["MAX_SAMPLES", "MAX_SEED"]

#: Largest seed of a rendered scene, a workcell or a comparison (numpy's 32-bit seeds).
MAX_SEED = 2**32 - 1

#: Most grasps :func:`experiments.compare.run_compare` samples for best-sampled.
MAX_SAMPLES = 10_000
