"""The workcell refuses an object its camera cannot see whole."""

import pytest

from experiments.sim import Workcell
from planner import Task, plan
from vision import rounded_rectangle


def test_an_object_wider_than_the_view_is_refused():
    task = Task(rounded_rectangle(700.0, 200.0, 10.0), rounded_rectangle(700.0, 170.0, 10.0))
    grasp = plan(task).best
    assert grasp is not None
    with pytest.raises(ValueError, match="does not fit in view"):
        Workcell(task, grasp, mesh_size=25.0)


def test_an_object_that_fits_is_accepted():
    task = Task(rounded_rectangle(300.0, 200.0, 10.0), rounded_rectangle(300.0, 170.0, 10.0))
    Workcell(task, plan(task).best, mesh_size=25.0)
