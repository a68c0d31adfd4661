"""The shared pipeline: typed failures, the variants as strategy objects, validation."""

import numpy as np
import pytest

from experiments.scenarios import ellipse
from planner import PlanDetails, PlannerError, Stage, StageFailure, Task, plan
from planner.convex.forceclosure import ForceClosureError, force_closure
from planner.heuristic import LITERAL, ROBUST, HeuristicOptions
from planner.heuristic.variants import variant_named
from planner.validation import check_array, check_choice, check_count, check_positive


def test_stage_failure_carries_the_stage_and_the_reason_text():
    failure = StageFailure(Stage.CURVATURE, "every candidate is curved")
    assert failure.stage is Stage.CURVATURE
    assert failure.reason == "curvature: every candidate is curved" == str(failure)
    assert Stage("vector closure") is Stage.VECTOR_CLOSURE
    with pytest.raises(ValueError):
        Stage("no such stage")


@pytest.mark.parametrize("method", ["heuristic", "convex", "exhaustive"])
def test_a_target_equal_to_the_object_fails_at_a_named_stage(method):
    result = plan(Task(ellipse(40.0, 30.0), ellipse(40.0, 30.0)), method=method)
    # one "nothing to do" test before any planner runs (issue 12, defect 3)
    assert result.best is None and result.failed_stage is Stage.PREPARE
    assert result.reason.startswith(f"{Stage.PREPARE}: ")
    assert isinstance(result.details, PlanDetails)


def test_an_object_narrower_than_a_finger_fails_at_curvature():
    result = plan(Task(ellipse(4.0, 3.0), ellipse(2.0, 3.5)))
    assert result.failed_stage is Stage.CURVATURE
    assert result.funnel[Stage.CURVATURE] == 0
    # the regions of the last attempt are kept for the figures
    assert result.details.regions is not None and len(result.details.regions) >= 3


@pytest.mark.parametrize("method", ["heuristic", "convex", "exhaustive"])
def test_a_found_grasp_has_no_failure_and_typed_details(method, tasks):
    result = plan(tasks["sponge-heart"], method=method)
    assert result.best is not None
    assert result.failed_stage is None and result.reason is None
    assert all(isinstance(k, Stage) for k in result.funnel)
    assert all(isinstance(k, Stage) for k in result.timings)
    assert result.details.prepared.initial.shape[1] == 2
    if method == "convex":
        assert len(result.details.evaluation) == len(result.details.candidates)
    else:
        assert result.details.evaluation is None


def test_heuristic_and_convex_share_the_front_stages(tasks):
    h = plan(tasks["sponge-heart"])
    c = plan(tasks["sponge-heart"], method="convex")
    front = (Stage.REGIONS, Stage.SUPPORT_REGIONS, Stage.TRIPLES, Stage.ALGORITHM_1)
    front += (Stage.VECTOR_CLOSURE, Stage.CURVATURE)
    assert [h.funnel[s] for s in front] == [c.funnel[s] for s in front]
    assert h.details.threshold == c.details.threshold


def test_variants_are_objects_with_their_own_rules(tasks):
    assert variant_named("robust") is ROBUST and variant_named("literal") is LITERAL
    dist = np.array([1.0, 2.0, 3.0, 6.0])
    assert LITERAL.thresholds(dist) == [3.0]
    assert ROBUST.thresholds(dist) == pytest.approx([3.0, 3.0 - 0.5 * dist.std(), 3.0 - dist.std()])
    assert (LITERAL.least_primary, ROBUST.least_primary) == (3, 2)
    result = plan(tasks["sponge-heart"], variant="literal")
    assert Stage.SUPPORT_REGIONS not in result.funnel
    assert result.details.variant == "literal"
    with pytest.raises(PlannerError, match="variant"):
        variant_named("loose")


def test_planner_error_is_a_value_error_and_carries_expected_and_received(tasks):
    with pytest.raises(PlannerError, match=r"method must be one of .* received 'magic'"):
        plan(tasks["round-heart"], method="magic")
    with pytest.raises(ValueError, match="variant"):
        HeuristicOptions(variant="loose")
    assert issubclass(ForceClosureError, PlannerError)
    with pytest.raises(ForceClosureError, match="method"):
        force_closure(np.eye(2), -np.eye(2), 1.0, method="magic")


def test_validation_helpers():
    assert check_choice("mode", "a", ("a", "b")) == "a"
    with pytest.raises(PlannerError, match=r"mode must be one of \('a', 'b'\), received 'c'"):
        check_choice("mode", "c", ("a", "b"))
    assert check_count("n", np.int64(3), 1) == 3
    for bad in (0, True, 2.0, "3"):
        with pytest.raises(PlannerError, match="n must be an integer >= 1"):
            check_count("n", bad, 1)
    assert check_positive("k", 2) == 2.0 and check_positive("k", 0, allow_zero=True) == 0.0
    for bad in (0, -1.0, np.nan, np.inf, "x"):
        with pytest.raises(PlannerError, match="k must be"):
            check_positive("k", bad)
    arr = check_array("contacts", np.zeros((4, 3, 2)), ("K", 3, 2))
    assert arr.dtype == np.float64 and arr.shape == (4, 3, 2)
    with pytest.raises(
        PlannerError, match=r"contacts must have shape \(K, 3, 2\), received \(4, 2\)"
    ):
        check_array("contacts", np.zeros((4, 2)), ("K", 3, 2))
    with pytest.raises(PlannerError, match="finite"):
        check_array("contacts", np.full((1, 3, 2), np.nan), ("K", 3, 2))
