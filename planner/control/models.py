"""The two shape controllers as objects of one small interface, chosen by name.

A controller model gives the feature Jacobian at each step (:meth:`jacobian`) and hears
what each step did (:meth:`observe`):

* :class:`DiminishingRigidity` (``"diminishing-rigidity"``, the paper's): the
  diminishing-rigidity Jacobian of the current contour and contacts, every step;
* :class:`Adaptive` (``"adaptive"``, beyond the paper): starts from the same Jacobian
  and corrects it after every step by a Broyden rank-one update from the observed
  motion of the visible features.
"""

from __future__ import annotations

import numpy as np

from planner.control.jacobian import DEFAULT_BROYDEN_GAIN, broyden_update, dr_jacobian
from planner.validation import check_positive


class DiminishingRigidity:
    """The paper's model: ``J_jf = exp(-k d_jf) u_f`` on the current contour.

    Parameters
    ----------
    k : float
        Influence decay rate, 1/mm.
    """

    name = "diminishing-rigidity"

    def __init__(self, k: float) -> None:
        self.k = float(k)

    def jacobian(self, features: np.ndarray, contacts: np.ndarray, push: np.ndarray) -> np.ndarray:
        """Feature Jacobian (2M, 3) for the next step.

        Parameters
        ----------
        features : ndarray, shape (M, 2)
            Current feature points, mm.
        contacts : ndarray, shape (3, 2)
            Current contacts, mm.
        push : ndarray, shape (3, 2)
            Unit push directions.

        Returns
        -------
        ndarray, shape (2M, 3)
        """
        return dr_jacobian(features, contacts, push, self.k)

    def observe(self, motion: np.ndarray, command: np.ndarray, observed: np.ndarray) -> None:
        """Hear the outcome of a step (the fixed model ignores it).

        Parameters
        ----------
        motion : ndarray, shape (M, 2)
            Observed feature motion, mm.
        command : ndarray, shape (3,)
            Commanded finger displacements, mm.
        observed : ndarray of bool, shape (M,)
            Features visible before and after the step.
        """


class Adaptive(DiminishingRigidity):
    """Diminishing rigidity as the prior, corrected online by Broyden updates.

    Parameters
    ----------
    k : float
        Influence decay rate of the initial model, 1/mm.
    gain : float
        Broyden gain in (0, 1] (:data:`planner.control.jacobian.DEFAULT_BROYDEN_GAIN`).
    """

    name = "adaptive"

    def __init__(self, k: float, gain: float = DEFAULT_BROYDEN_GAIN) -> None:
        super().__init__(k)
        if check_positive("broyden_gain", gain) > 1.0:
            raise ValueError(f"broyden_gain must lie in (0, 1], received {gain!r}")
        self.gain = float(gain)
        self.model: np.ndarray | None = None

    def jacobian(self, features: np.ndarray, contacts: np.ndarray, push: np.ndarray) -> np.ndarray:
        """The learnt Jacobian (2M, 3); the diminishing-rigidity one before the first step.

        Parameters as :meth:`DiminishingRigidity.jacobian` (used for the first model only).
        """
        if self.model is None:
            self.model = super().jacobian(features, contacts, push)
        return self.model

    def observe(self, motion: np.ndarray, command: np.ndarray, observed: np.ndarray) -> None:
        """Broyden-update the model from the step's observed feature motion.

        Parameters as :meth:`DiminishingRigidity.observe`; only the rows of the observed
        features change (:func:`planner.control.jacobian.broyden_update`).
        """
        if self.model is not None:
            self.model = broyden_update(self.model, motion, command, self.gain, observed)


CONTROLLERS = {cls.name: cls for cls in (DiminishingRigidity, Adaptive)}
