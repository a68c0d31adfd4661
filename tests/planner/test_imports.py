"""Importing the planner is cheap: cvxpy is loaded only by the solver paths that need it."""

import subprocess
import sys

import pytest


def _loads_cvxpy(code: str) -> bool:
    """Run ``code`` in a fresh interpreter; whether cvxpy ends up in sys.modules."""
    probe = f"{code}\nimport sys\nprint('cvxpy' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120
    )
    return out.stdout.strip().splitlines()[-1] == "True"


HEURISTIC = (
    "from experiments.scenarios import canonical_tasks\n"
    "from planner import plan\n"
    "result = plan(canonical_tasks()['sponge-heart'])\n"
    "assert result.best is not None, result.reason\n"
)


@pytest.mark.parametrize(
    "code",
    [
        "import planner",
        "import planner, planner.heuristic, planner.exhaustive",
        "from planner.convex.reshaping import box_least_squares, diminishing_rigidity_jacobian",
        HEURISTIC,
        HEURISTIC.replace("'sponge-heart'])", "'sponge-heart'], method='convex')"),
        "from planner import force_closure\n"
        "force_closure([[1.0, 0], [-1, 1], [-1, -1]], [[-1.0, 0], [1, -1], [1, 1]], 1.0,"
        " method='fast')",
    ],
    ids=["import", "subpackages", "jacobian", "heuristic-plan", "convex-fast-plan", "fc-fast"],
)
def test_cvxpy_is_not_loaded(code):
    assert not _loads_cvxpy(code)


@pytest.mark.parametrize(
    "code",
    [
        "from planner import force_closure\n"
        "force_closure([[1.0, 0], [-1, 1], [-1, -1]], [[-1.0, 0], [1, -1], [1, 1]], 1.0)",
        "from planner.convex.forceclosure import build_force_closure",
    ],
    ids=["socp", "dpp-builder"],
)
def test_the_solver_paths_load_cvxpy_on_first_use(code):
    assert _loads_cvxpy(code)
