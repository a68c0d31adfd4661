"""The bounded step of the shape controllers: a 3-variable box-constrained least squares.

Each step solves

    min_d  sum_r w_r ||J_r d - lambda e_r||^2 + rho ||d||^2
    s.t.   0 <= travel + d <= stroke,   lo_step <= d <= d_max,

over residual points ``r`` of the contour (:mod:`planner.control.correspondence`),
``w_r`` the arc length each stands for (the weighting of the convex ranking, so that
``rho`` has the ranking's meaning and default), ``lo_step = 0`` (no finger pulls away
from its contact) or ``-d_max`` when retracting is allowed. With ``H = J^T W J + rho I``
and ``g = lambda J^T W e`` it is ``min d^T H d - 2 g^T d`` over a
box ``[lo, hi]``.

Two solvers, which agree to 1e-6 mm (tests):

* ``"fast"``: exact, the project's active-set enumeration
  (:func:`planner.convex.reshaping.box_least_squares`) after the change of variables
  ``d = lo + (hi - lo) z``, ``0 <= z <= 1``;
* ``"cvxpy"``: a cvxpy problem with Parameters (DPP), compiled once per
  :class:`StepQP` and re-solved by Clarabel at every step. cvxpy is imported on
  first use only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.convex.reshaping import box_least_squares

QP_SOLVERS = ("fast", "cvxpy")

# Clarabel settings of the cvxpy path: tight enough for the 1e-6 mm agreement.
CLARABEL_TIGHT = {
    "tol_gap_abs": 1e-12,
    "tol_gap_rel": 1e-12,
    "tol_feas": 1e-12,
    "tol_ktratio": 1e-10,
    "max_iter": 200,
}


def step_bounds(
    travel: np.ndarray, stroke: float, max_step: float, retract: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Box ``[lo, hi]`` of one step's finger displacements, mm.

    Parameters
    ----------
    travel : ndarray, shape (3,)
        Current travel of F1, F2, F3 along their paths, mm, in ``[0, stroke]``.
    stroke : float
        Largest travel, mm.
    max_step : float
        Largest displacement of one finger in one step, mm (> 0).
    retract : bool
        Whether a finger may move back (by up to ``max_step``, not below travel 0).

    Returns
    -------
    lo, hi : ndarray, shape (3,)
        ``lo = max(-travel, -max_step)`` when retracting, else 0;
        ``hi = min(stroke - travel, max_step)``; ``lo <= hi``.
    """
    t = np.asarray(travel, dtype=np.float64)
    hi = np.clip(np.minimum(stroke - t, max_step), 0.0, None)
    lo = np.clip(np.maximum(-t, -max_step), None, 0.0) if retract else np.zeros(3)
    return lo, hi


def normal_equations(
    jacobian: np.ndarray, displacement: np.ndarray, weights: np.ndarray, gain: float, reg: float
) -> tuple[np.ndarray, np.ndarray]:
    """``H = J^T W J + rho I`` and ``g = lambda J^T W e`` of the step, W the arc weights.

    Parameters
    ----------
    jacobian : ndarray, shape (2R, 3)
        Jacobian of the ``R`` residual points (rows ``2r``: x, ``2r + 1``: y), e.g.
        :meth:`planner.control.correspondence.Residuals.stack` of the features'.
    displacement : ndarray, shape (R, 2)
        Desired displacement ``e`` of the points, mm.
    weights : ndarray, shape (R,)
        Arc length ``w_r`` each point stands for, mm.
    gain : float
        ``lambda`` in (0, 1].
    reg : float
        ``rho >= 0``, mm.

    Returns
    -------
    hessian : ndarray, shape (3, 3)
    rhs : ndarray, shape (3,)
    """
    w = np.repeat(np.asarray(weights, dtype=np.float64), 2)
    wj = jacobian * w[:, None]
    hessian = jacobian.T @ wj + reg * np.eye(3)
    rhs = gain * (wj.T @ displacement.reshape(-1))
    return hessian, rhs


def solve_step_fast(
    hessian: np.ndarray, rhs: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """Exact minimiser of ``d^T H d - 2 g^T d`` over ``lo <= d <= hi``.

    Parameters
    ----------
    hessian : ndarray, shape (3, 3)
        Positive semi-definite ``H`` (positive definite for a unique answer).
    rhs : ndarray, shape (3,)
        ``g``.
    lo, hi : ndarray, shape (3,)
        Bounds, ``lo <= hi``, mm.

    Returns
    -------
    ndarray, shape (3,)
        The optimal step, mm, within the box.
    """
    width = hi - lo
    scale = width[:, None] * width[None, :]
    gram = hessian * scale
    g = width * (rhs - hessian @ lo)
    z = box_least_squares(gram[None], g[None], 1.0, 0.0)[0]
    return np.clip(lo + width * z, lo, hi)


class StepQP:
    """The step as a cvxpy problem with Parameters, compiled on the first solve.

    Attributes
    ----------
    problem : cvxpy.Problem
        Variable ``step`` (3,); Parameters ``U`` (3, 3) with ``U^T U = H``, ``c`` (3,)
        with ``U^T c = g``, ``lo`` and ``hi`` (3,). DPP: re-solves reuse the
        canonicalisation.
    solver_options : dict
        Clarabel settings (:data:`CLARABEL_TIGHT` by default).
    """

    def __init__(self, solver_options: dict[str, Any] | None = None) -> None:
        import cvxpy as cp

        step = cp.Variable(3, name="step")
        self._u = cp.Parameter((3, 3), name="U")
        self._c = cp.Parameter(3, name="c")
        self._lo = cp.Parameter(3, name="lo")
        self._hi = cp.Parameter(3, name="hi")
        self._step = step
        objective = cp.Minimize(cp.sum_squares(self._u @ step - self._c))
        self.problem = cp.Problem(objective, [step >= self._lo, step <= self._hi])
        self.solver_options = dict(CLARABEL_TIGHT if solver_options is None else solver_options)

    def solve(
        self, hessian: np.ndarray, rhs: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> np.ndarray:
        """Minimise ``d^T H d - 2 g^T d`` over ``lo <= d <= hi`` with Clarabel.

        Parameters
        ----------
        hessian : ndarray, shape (3, 3)
            Positive definite ``H``.
        rhs : ndarray, shape (3,)
            ``g``.
        lo, hi : ndarray, shape (3,)
            Bounds, mm.

        Returns
        -------
        ndarray, shape (3,)
            The step, mm, clipped into the box.

        Raises
        ------
        ValueError
            When ``H`` is not positive definite or Clarabel returns no solution.
        """
        from planner.convex.forceclosure import solve_clarabel

        try:
            chol = np.linalg.cholesky(hessian)
        except np.linalg.LinAlgError:
            raise ValueError("the step's Hessian is not positive definite: use reg > 0") from None
        self._u.value = chol.T
        self._c.value = np.linalg.solve(chol, rhs)
        self._lo.value = np.asarray(lo, dtype=np.float64)
        self._hi.value = np.asarray(hi, dtype=np.float64)
        status, raw, _ = solve_clarabel(self.problem, self.solver_options)
        value = self._step.value
        if value is None or status not in ("optimal", "inaccurate"):
            raise ValueError(f"Clarabel found no step ({raw})")
        return np.clip(value, lo, hi)
