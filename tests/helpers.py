"""Helpers shared by the tests (internal to the test suite): an independent force-closure LP."""

import numpy as np
from scipy.optimize import linprog


def lp_force_closure(points, normals, mu):
    """Planar frictional force closure by an LP on the two edges of each friction cone.

    Force closure iff the origin is strictly inside the convex cone of the edge
    wrenches: the LP max t s.t. W lambda = 0, sum lambda = 1, lambda >= t has t > 0, and
    the wrenches span R^3. Torques are scaled by the contacts' radius of gyration.
    """
    p = np.asarray(points, float)
    n = np.asarray(normals, float)
    length = np.sqrt(((p - p.mean(0)) ** 2).sum(1).mean()) or 1.0
    cols = []
    for pi, ni in zip(p, n, strict=True):
        t = np.array([-ni[1], ni[0]])
        for sign in (1.0, -1.0):
            f = ni + sign * mu * t
            f = f / np.linalg.norm(f)
            torque = ((pi - p.mean(0))[0] * f[1] - (pi - p.mean(0))[1] * f[0]) / length
            cols.append([f[0], f[1], torque])
    w = np.array(cols).T
    m = w.shape[1]
    c = np.zeros(m + 1)
    c[-1] = -1.0
    a_eq = np.zeros((4, m + 1))
    a_eq[:3, :m] = w
    a_eq[3, :m] = 1.0
    b_eq = np.array([0, 0, 0, 1.0])
    a_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=np.zeros(m),
        A_eq=a_eq,
        b_eq=b_eq,
        bounds=[(0, None)] * m + [(None, None)],
        method="highs",
    )
    return res.status == 0 and -res.fun > 1e-9 and np.linalg.matrix_rank(w, 1e-9) == 3
