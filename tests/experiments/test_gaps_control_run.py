"""experiments.control's refusals when no grasp exists, which no test reached: the
closed loop names the planner and its reason before any workcell is built, and the poor
grasp of the comparison says why none passes the constraints."""

from __future__ import annotations

import pytest

from experiments import control
from experiments.scenarios import rounded_rectangle
from planner import Stage, Task, plan

SPONGE = rounded_rectangle(100.0, 70.0, 5.0)
#: The target 80 mm off the sponge: the fingers would have to pull (push-only refusal).
PULL = Task(SPONGE, SPONGE + [0.0, 80.0])


@pytest.mark.parametrize("method", control.METHOD_NAMES)
def test_the_loop_refuses_a_task_without_grasp_before_building_the_workcell(method):
    built = []

    def factory(*args, **kwargs):
        built.append(args)
        raise AssertionError("the workcell must not be built without a grasp")

    reason = plan(PULL, method=method).reason
    assert reason
    with pytest.raises(ValueError) as caught:
        control.run_control(PULL, method=method, steps=2, cell_factory=factory)
    assert str(caught.value) == f"the {method} planner found no grasp: {reason}"
    assert built == []


def test_the_poor_grasp_refuses_a_task_the_exhaustive_baseline_cannot_grasp():
    result = plan(PULL, method="exhaustive", max_grasps=1_000_000)
    assert result.failed_stage is Stage.PUSH_ONLY
    with pytest.raises(ValueError) as caught:
        control.poor_grasp(PULL)
    assert str(caught.value) == f"no grasp passes the constraints: {result.reason}"
