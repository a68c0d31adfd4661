"""The return to the best travels when it runs out of moves while still coming closer.

:meth:`planner.control.ShapeController.run` returns a retracting loop that stalled to
the travels of its best observation in at most ``ceil(distance / max_step) + 2`` moves.
A sluggish hand that executes only half of every move back comes closer each time but
does not get there within those moves; the reason must say so, not that the hand came
no closer (the words of a blocked finger).
"""

from __future__ import annotations

import numpy as np

from tests.planner.control.fakes import LinearHand
from tests.planner.control.test_controller import _run, _StuckHand, _worsening


class _SluggishHand(LinearHand):
    """Executes the whole of every push but only half of every move back."""

    def move(self, displacements):
        d = np.array(displacements, float)
        super().move(np.where(d < 0.0, 0.5 * d, d))


def test_a_return_that_runs_out_of_moves_while_coming_closer_says_so():
    result = _run(_worsening(_SluggishHand), "diminishing-rigidity", patience=4)
    assert result.stop == "stalled"
    back = result.travels[result.returning.size - int(result.returning.sum()) :]
    gaps = np.abs(back - result.travels[0]).max(axis=1)  # the best travels are step 0's
    assert np.all(np.diff(gaps) < 0)  # every return move came closer
    moves = int(result.returning.sum())
    assert moves == int(np.ceil(gaps[0] / 2.0)) + 2  # the most the return makes
    assert "did not come closer" not in result.reason
    assert f"stopped {gaps[-1]:.3g} mm short after {moves} return moves" in result.reason


def test_a_blocked_finger_still_reads_as_coming_no_closer():
    result = _run(_worsening(_StuckHand), "diminishing-rigidity", patience=4)
    assert result.stop == "stalled" and "(the hand did not come closer)" in result.reason
