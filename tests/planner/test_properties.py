"""Property-based tests of every planner (issue 12), with hypothesis derandomized.

* Malformed input of every kind raises nothing but ``ValueError`` (or a subclass).
* Every returned grasp of every method, on random simple polygons (star-shaped and bent,
  20 to 300 mm, random placements and palm offsets up to 10 mm), has ``phi >= 90`` deg,
  ``beta < alpha`` at every contact, contacts within 0.5 mm of the input contour and
  force closure by the hand's own pushes by the independent HiGHS edge LP
  (:func:`experiments.bench_robustness.check_grasp`).
* The funnel never increases along a chain of filters of the same candidates.

Cost: about 30 s on one core. The example counts are set for that; the exhaustive
baseline samples every 3 deg here (its default 1 deg costs about 1 s a plan) and the
200-task sweep at the defaults is ``shapegrasp bench robustness``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from experiments.bench_robustness import check_grasp, random_task
from planner import Stage, Task, plan
from vision.scene import ellipse

METHODS = ("heuristic", "exhaustive", "convex")
COARSE = {"exhaustive": {"theta_step_deg": 3.0, "phi_step_deg": 3.0}}

#: Chains of stages that filter the same candidates, in order (a stage may be absent).
CHAINS = {
    "heuristic": [
        (Stage.TRIPLES, Stage.ALGORITHM_1, Stage.VECTOR_CLOSURE, Stage.CURVATURE),
        (Stage.ACCURATE_GRASPS, Stage.FRICTION_CONES, Stage.FORCE_CLOSURE_HAND),
    ],
    "convex": [
        (Stage.TRIPLES, Stage.ALGORITHM_1, Stage.VECTOR_CLOSURE, Stage.CURVATURE),
        (
            Stage.ACCURATE_GRASPS,
            Stage.FORCE_CLOSURE_FREE,
            Stage.FORCE_CLOSURE_HAND,
            Stage.RANKING,
        ),
    ],
    "exhaustive": [
        (
            Stage.SAMPLED_GRASPS,
            Stage.PUSH_ONLY,
            Stage.VECTOR_CLOSURE,
            Stage.CURVATURE,
            Stage.FRICTION_CONES,
            Stage.FORCE_CLOSURE_HAND,
            Stage.RANKING,
        )
    ],
}

PROPERTY = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def funnel_faults(method: str, funnel: dict) -> list[str]:
    faults = []
    for chain in CHAINS[method]:
        counts = [(s, funnel[s]) for s in chain if s in funnel]
        for (a, na), (b, nb) in zip(counts, counts[1:], strict=False):
            if nb > na:
                faults.append(f"{b} {nb} > {a} {na}")
    if Stage.RANKING in funnel and funnel[Stage.RANKING] > 10:
        faults.append(f"ranking {funnel[Stage.RANKING]} > max_grasps")
    return faults


@pytest.mark.parametrize("method", METHODS)
@PROPERTY
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(20.0, 300.0))
def test_every_returned_grasp_is_valid_and_the_funnel_never_increases(method, seed, scale):
    task = random_task(np.random.default_rng(seed), scale=scale)
    result = plan(task, method=method, **COARSE.get(method, {}))
    for grasp in result.grasps:
        assert check_grasp(grasp, task) == []
    assert funnel_faults(method, result.funnel) == []
    assert (result.best is None) == (result.reason is not None)


# --------------------------------------------------------------------------- malformed input

GOOD = ellipse(40.0, 30.0)

junk_arrays = st.one_of(
    st.none(),
    st.text(max_size=5),
    st.integers(-5, 5),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=7),
    st.lists(
        st.tuples(
            st.one_of(st.floats(-1e308, 1e308), st.sampled_from([np.nan, np.inf, -np.inf])),
            st.floats(-1e3, 1e3),
        ),
        max_size=6,
    ),
    st.lists(st.tuples(st.complex_numbers(max_magnitude=10.0), st.floats(-5, 5)), max_size=5),
    st.sampled_from(
        [
            np.zeros((0, 2)),
            np.zeros((5, 3)),
            np.ones((4, 1, 2)),
            [[0, 0], [1, 1], [2, 2]],  # collinear
            [[0, 0], [1, 1], [1, 0], [0, 1]],  # bow tie
            [[0, 0], [1, 0], [0, 1], [0, 0], [1, 0], [0, 1]],  # traced twice
            np.array([["a", "b"], ["c", "d"], ["e", "f"]]),
            np.array([[1, 2], [3, 4], [5, 6]], dtype=object),
            [[1, 2], [3], [5, 6]],
            GOOD + 1e300,
        ]
    ),
)

junk_options = st.dictionaries(
    st.sampled_from(["points", "max_grasps", "variant", "curvature_turn_deg", "refine", "bogus"]),
    st.one_of(
        st.integers(-10, 10),
        st.sampled_from([23, 5001, 10**7, 2**70]),  # just outside the bounds, and huge
        st.floats(allow_nan=True, allow_infinity=True),
        st.booleans(),
        st.text(max_size=4),
        st.none(),
    ),
    max_size=2,
)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(
    initial=junk_arrays,
    target=junk_arrays,
    centre=st.one_of(junk_arrays, st.tuples(st.floats(), st.floats())),
    which=st.integers(0, 3),
    method=st.sampled_from([*METHODS, "bogus", None]),
    options=junk_options,
)
def test_malformed_input_raises_only_value_errors(initial, target, centre, which, method, options):
    # which = 0: junk contours; 1: good contours, junk centre; 2, 3: a good task, junk options
    parts = [initial, target, centre] if which == 0 else [GOOD, 1.2 * GOOD, centre]
    if which >= 2:
        parts[2] = (0.0, 0.0)
    try:
        task = Task(*parts)
        if which >= 2 and options:
            plan(task, method=method, **options)
    except ValueError:
        pass
