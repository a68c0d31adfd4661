"""Fixtures shared by the planner tests (internal to the test suite): the canonical tasks."""

import pytest

from experiments.scenarios import canonical_tasks
from planner import Task


@pytest.fixture(scope="session")
def tasks() -> dict[str, Task]:
    """The canonical reshaping tasks of :func:`experiments.scenarios.canonical_tasks`."""
    return canonical_tasks()
