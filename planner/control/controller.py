"""The closed shape-control loop (paper Fig. 4, phase 3): observe, correspond, step, move.

Per step, :class:`ShapeController`

1. **observes** the contour (mm, palm frame) through the injected observer, its only
   view of the object (``vision.observer.ContourObserver`` tracks it in camera frames
   and masks the fingertips; the controller never reads a simulator's truth);
2. **corresponds** it with the target (:mod:`planner.control.correspondence`): ``M``
   feature points on polar rays about the palm centre, the desired displacement ``e``
   by closest points both ways (default) or along each ray, and the contour error
   (:func:`contour_error`) for the stopping rule;
3. takes the **Jacobian** of the chosen model (:mod:`planner.control.models`): the
   paper's diminishing rigidity, or the adaptive Broyden-corrected one;
4. solves the bounded **step QP** (:mod:`planner.control.step`) and moves the fingers;
   the per-step limit is a trust radius: halved after a step that made the observed
   error grow, restored (doubled, up to ``max_step``) after one that reduced it.

It stops when the error is below ``tolerance``, when the error has not improved by
``min_improvement`` for ``patience`` steps, when the QP commands no motion (every
useful finger at a bound, or no push helps), at the step budget, when the hand
reports the grasp lost, or when the hand fails a move (a ``ValueError`` or
``RuntimeError`` of ``move``: the step is still observed and recorded, so that the
result keeps what happened); the reason is reported. When fingers may move back
(``retract``, default) and the loop stopped on its own rules (stalled, no step, budget)
worse than its best observation, it first returns to that observation's travels.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from hand import BarrettHand, HandDriver
from planner.contacts import check_grasp_on_object
from planner.control.correspondence import (
    CORRESPONDENCES,
    closest_point_residuals,
    feature_angles,
    polar_features,
    polar_residuals,
)
from planner.control.error import FixedContour, contour_error, error_reduction
from planner.control.jacobian import DEFAULT_BROYDEN_GAIN, contacts_on_contour
from planner.control.models import CONTROLLERS
from planner.control.occlusion import hidden_by_fingertips
from planner.control.step import QP_SOLVERS, StepQP, normal_equations, solve_step_fast, step_bounds
from planner.convex.reshaping import DEFAULT_REG_RATIO, default_stiffness
from planner.geometry import nearest_on_contour
from planner.types import Grasp, Task
from planner.validation import check_choice, check_count, check_flags, check_positive

PARTS = ("tracking", "correspondence", "jacobian", "qp", "hand", "frame")
"""Timed parts of a step. ``hand`` is the driver's move (a simulator's solve) and
``frame`` the observer's wait for its frame source (a renderer or camera, when the
observer reports it as ``frame_seconds``); both are reported apart from the
controller's own time."""

#: A feature gap (mm) above which the stopping reason warns that the object is not
#: star-shaped about the palm centre (about a pixel at the Kinect's working depths).
FEATURE_GAP_WARN = 1.0

STOPS = (
    "tolerance",
    "stalled",
    "no-step",
    "budget",
    "grasp-lost",
    "hand-error",
    "observation-lost",
)
"""Why a loop stops. ``observation-lost``: after a move the observer could not give a
contour (the camera or the tracking failed, or it returned NaN or infinite coordinates
or a contour that :func:`contour_error` refuses) and the hand does not report the grasp lost;
a failed observation after a move the hand reports lost stops as ``grasp-lost``. Such a
last move is not recorded as a step (nothing was observed after it)."""


@dataclass(frozen=True)
class ControlOptions:
    """Options of the shape controllers (defaults documented, not tuned to a test).

    Parameters
    ----------
    max_steps : int
        Step budget (40: at 2 mm a step, twice the 20 mm stroke).
    tolerance : float
        Stop below this contour error, mm (0.5 mm: about half a Kinect pixel at 600 mm,
        the level of the tracking noise).
    patience : int
        Stop after this many steps without improving the best error (10: after a bad
        step the trust radius halves, and a few steps go to shrinking it before the
        model, or the adaptive model's update, turns the step).
    min_improvement : float
        Least decrease of the best error that counts as an improvement, mm (0.02).
    gain : float
        ``lambda``: fraction of the desired displacement aimed at per step (0.5).
    max_step : float
        Largest displacement of a finger per step, mm (2 mm).
    retract : bool
        Whether fingers may move back, by up to ``max_step`` a step and not below travel
        0 (True). A retracting loop that stops on ``stalled``, ``no-step`` or ``budget``
        with an error more than ``min_improvement`` above its best observation first
        returns to that observation's travels (the errors it observed, not its model,
        say where that is), in moves of at most ``max_step`` that are recorded as steps
        (beyond the budget, if it was used up). False: no finger ever pulls away from its
        contact.
    reg : float, optional
        Ridge ``rho`` of the step QP, mm; the convex ranking's ``1e-3 / k`` if None.
    k : float, optional
        Diminishing-rigidity decay, 1/mm; the convex ranking's ``ln 2 / finger_width``.
    features : int
        Number of polar feature rays (180, 2 deg apart: about 1.5 mm on a sponge).
    broyden_gain : float
        Gain of the adaptive controller's Broyden update
        (:data:`planner.control.jacobian.DEFAULT_BROYDEN_GAIN`, 0.5).
    qp : {"fast", "cvxpy"}
        Step solver: the exact active-set enumeration or cvxpy + Clarabel (DPP).
    min_command : float
        A step whose largest finger displacement is below this is no step, mm (1e-3;
        below ``max_step``).
    mask_margin : float
        Clearance around a fingertip within which features count as hidden, mm (2).
    hand : BarrettHand
        Stroke and finger width (the driver's ``stroke`` and ``fingertip_radius`` win
        when it has them; ``k`` then comes from the driver's fingertips, twice their
        radius standing for the finger width).
    trust_region : bool
        Adapt the per-step limit to what the steps achieve (True): after a step that
        made the observed error grow, the limit is halved (the model was trusted too far);
        after one that reduced it, doubled back up to ``max_step``. False keeps
        ``max_step`` throughout.
    correspondence : {"closest", "polar"}
        How the desired displacement is formed
        (:data:`planner.control.correspondence.CORRESPONDENCES`): closest points both
        ways, a Gauss-Newton surrogate of the contour error the loop is judged by
        (default), or each feature toward the target's crossing of its polar ray.
    """

    max_steps: int = 40
    tolerance: float = 0.5
    patience: int = 10
    min_improvement: float = 0.02
    gain: float = 0.5
    max_step: float = 2.0
    retract: bool = True
    reg: float | None = None
    k: float | None = None
    features: int = 180
    broyden_gain: float = DEFAULT_BROYDEN_GAIN
    qp: str = "fast"
    min_command: float = 1e-3
    mask_margin: float = 2.0
    hand: BarrettHand = field(default_factory=BarrettHand)
    trust_region: bool = True
    correspondence: str = "closest"

    def __post_init__(self) -> None:
        for name in ("max_steps", "patience", "features"):
            check_count(name, getattr(self, name), 1)
        check_flags(retract=self.retract, trust_region=self.trust_region)
        # check_positive refuses strings, None, booleans and arrays with one clear message
        for name in ("tolerance", "gain", "max_step", "min_command", "broyden_gain"):
            check_positive(name, getattr(self, name))
        for name in ("min_improvement", "mask_margin"):
            check_positive(name, getattr(self, name), allow_zero=True)
        if self.min_command >= self.max_step:  # every command would read as no motion
            raise ValueError(
                f"min_command ({self.min_command!r} mm) must be below max_step "
                f"({self.max_step!r} mm): a smaller command counts as no motion"
            )
        if self.gain > 1.0:
            raise ValueError(f"gain must lie in (0, 1], received {self.gain!r}")
        if self.broyden_gain > 1.0:
            raise ValueError(f"broyden_gain must lie in (0, 1], received {self.broyden_gain!r}")
        check_choice("correspondence", self.correspondence, CORRESPONDENCES)
        check_choice("qp", self.qp, QP_SOLVERS)
        if self.k is not None:
            check_positive("k (1/mm)", self.k)
        if self.reg is not None:
            check_positive("reg (mm)", self.reg, allow_zero=True)
        if self.qp == "cvxpy" and self.reg == 0:
            raise ValueError("the cvxpy step needs reg > 0 (a Cholesky factor of the Hessian)")
        feature_angles(self.features)
        if not isinstance(self.hand, BarrettHand):
            raise ValueError(f"hand must be a BarrettHand, received {type(self.hand).__name__}")

    def stiffness_for(self, finger_width: float) -> float:
        """``k`` for fingers of ``finger_width`` mm, 1/mm: ``k`` where given, else
        :func:`planner.convex.reshaping.default_stiffness` of that width."""
        return default_stiffness(finger_width) if self.k is None else float(self.k)

    def ridge_for(self, stiffness: float) -> float:
        """``rho`` for the stiffness ``k`` (1/mm), mm: ``reg`` where given, else
        ``DEFAULT_REG_RATIO / k``."""
        return DEFAULT_REG_RATIO / stiffness if self.reg is None else float(self.reg)

    @property
    def stiffness(self) -> float:
        """``k`` from these options, 1/mm: ``k``, or from the options' hand's finger
        width (:attr:`ShapeController.stiffness` is the one in use: from the driver's
        fingertips when it reports them)."""
        return self.stiffness_for(self.hand.finger_width)

    @property
    def ridge(self) -> float:
        """``rho`` from these options, mm (:meth:`ridge_for` of :attr:`stiffness`)."""
        return self.ridge_for(self.stiffness)


@dataclass(frozen=True)
class ControlResult:
    """Outcome of a closed loop: one row per observation (index 0: before any move).

    Attributes
    ----------
    controller : str
        ``"diminishing-rigidity"`` or ``"adaptive"``.
    errors : ndarray, shape (S + 1,)
        Contour error of the observed contour against the target, mm.
    travels : ndarray, shape (S + 1, 3)
        Finger travels reported by the hand, mm.
    commands : ndarray, shape (S, 3)
        Commanded finger displacements, mm.
    status : list of tuple of str or None
        Contact state of each finger per observation (``"open" | "stick" | "slip"``)
        when the driver reports ``contact_states()``, else None.
    normal_force, tangential_force : ndarray, shape (S + 1, 3)
        Contact forces, N (NaN when the driver does not report them).
    timings : dict of str to ndarray, shape (S,)
        Seconds per step in each of :data:`PARTS` (tracking: the observation after
        the move, without the wait for its frame).
    contours : list of ndarray, shape (M, 2)
        Observed contours, mm.
    fingertips : ndarray, shape (S + 1, 3, 2)
        Fingertip centres reported by the hand, mm.
    step_limits : ndarray, shape (S,)
        The per-step limit after each step, mm: the trust radius after a model step,
        ``max_step`` for a move of the return to the best travels.
    returning : ndarray of bool, shape (S,)
        Moves of the return to the best travels (no model step; excluded from
        :attr:`step_time`).
    stop : str
        One of :data:`STOPS`.
    reason : str
        The stopping reason in words.
    feature_gap : float
        Farthest the task's object contour lies from the outline of its polar features
        (the outermost crossing of each ray from the palm centre), mm. Above
        :data:`FEATURE_GAP_WARN` the object is not star-shaped about the centre: the
        controller observes and reduces the error of that outline, which cuts across the
        object's concavities, and the reason says so.
    """

    controller: str
    errors: np.ndarray
    travels: np.ndarray
    commands: np.ndarray
    status: list[tuple[str, ...] | None]
    normal_force: np.ndarray
    tangential_force: np.ndarray
    timings: dict[str, np.ndarray]
    contours: list[np.ndarray]
    fingertips: np.ndarray
    step_limits: np.ndarray
    returning: np.ndarray
    stop: str
    reason: str
    feature_gap: float = 0.0

    @property
    def steps(self) -> int:
        """Number of moves made."""
        return int(self.commands.shape[0])

    @property
    def final_contour(self) -> np.ndarray:
        """The last observed contour (M, 2), mm."""
        return self.contours[-1]

    @property
    def initial_error(self) -> float:
        """Observed error before the first move, mm."""
        return float(self.errors[0])

    @property
    def final_error(self) -> float:
        """Observed error after the last move, mm."""
        return float(self.errors[-1])

    @property
    def reduction(self) -> float:
        """``1 - final_error / initial_error`` (observed errors)."""
        return error_reduction(self.initial_error, self.final_error)

    @property
    def step_time(self) -> np.ndarray:
        """Controller time per model step, s: tracking + correspondence + Jacobian + QP.

        The moves of the return to the best travels are left out (no model step).
        """
        own = ("tracking", "correspondence", "jacobian", "qp")
        per = sum(self.timings[p] for p in own) + np.zeros(self.steps)
        return per[~self.returning]


@dataclass(frozen=True)
class ControlStep:
    """One observation of the loop, passed to the ``callback`` of :meth:`ShapeController.run`.

    Attributes
    ----------
    step : int
        0 before any move, then the number of moves made.
    error : float
        Observed contour error, mm.
    travel : ndarray, shape (3,)
        Finger travels, mm.
    command : ndarray, shape (3,)
        Displacement commanded to reach this observation (zeros at step 0), mm.
    status : tuple of str or None
        Contact states, when the driver reports them.
    """

    step: int
    error: float
    travel: np.ndarray
    command: np.ndarray
    status: tuple[str, ...] | None


def _contact_report(
    driver: Any,
) -> tuple[tuple[str, ...] | None, np.ndarray, np.ndarray, bool, str]:
    """Status, normal and tangential forces, lost flag and reason, from the driver if given."""
    report = getattr(driver, "contact_states", None)
    if report is None:
        return None, np.full(3, np.nan), np.full(3, np.nan), False, ""
    state = report()
    status = getattr(state, "status", None)
    normal = getattr(state, "normal_force", None)
    tangential = getattr(state, "tangential_force", None)
    return (
        None if status is None else tuple(str(s) for s in status),
        np.full(3, np.nan) if normal is None else np.asarray(normal, dtype=np.float64),
        np.full(3, np.nan) if tangential is None else np.asarray(tangential, dtype=np.float64),
        bool(getattr(state, "lost", False)),
        str(getattr(state, "reason", "") or ""),
    )


def _check_observer(observer: object) -> None:
    """Refuse an observer that is not callable, or whose signature cannot take the two
    arguments ``(fingertips, radius)``: a frame source (``Workcell.render``, a camera's
    grab) passed in its place failed only at the first step, with a TypeError."""
    if not callable(observer):
        raise ValueError("observer must be callable: observer(fingertips, radius) -> contour")
    call = inspect.getattr_static(type(observer), "__call__", None)
    static = isinstance(call, (staticmethod, classmethod))
    target = type(observer).__call__ if static else observer
    try:  # a static or class __call__ takes no self: inspect's view of the instance drops one
        signature = inspect.signature(target)
    except (TypeError, ValueError):  # a builtin without one: taken on trust
        return
    try:
        signature.bind(np.zeros((3, 2)), 1.0)
    except TypeError:
        raise ValueError(
            f"observer must take (fingertips (3, 2) mm, radius mm) and return the contour "
            f"in mm; {getattr(observer, '__qualname__', type(observer).__name__)}"
            f"{signature} cannot. A frame source (such as Workcell.render) is wrapped by "
            f"vision.ContourObserver(source, view, task.initial), which tracks the contour "
            f"in its frames"
        ) from None


class ShapeController:
    """Closed-loop shape control of a grasped object (paper Fig. 4, phase 3).

    Parameters
    ----------
    hand_driver : hand.HandDriver
        The hand, already configured for the grasp (``configure(theta_c, phi)``), its
        fingertips at their start positions on the grasp's finger paths.
    observer : callable
        ``observer(fingertips (3, 2) mm, radius mm) -> contour (N, 2) mm`` in the palm
        frame: the controller's only view of the object (e.g.
        ``vision.observer.ContourObserver``).
    task : planner.Task
        Target contour and palm centre (the polar pole), mm.
    grasp : planner.Grasp
        The grasp: its push directions are the finger paths' directions.
    controller : {"diminishing-rigidity", "adaptive"}
        The model of the step's Jacobian.
    **options
        Fields of :class:`ControlOptions`.

    Raises
    ------
    ValueError
        For an unknown controller or option, a driver without the
        :class:`hand.HandDriver` calls, an observer that is not callable or cannot
        take ``(fingertips, radius)`` (a frame source in its place), a task or
        grasp of the wrong type, or a grasp whose contacts are not on the task's object
        (:func:`planner.contacts.check_grasp_on_object`).
    """

    def __init__(
        self,
        hand_driver: HandDriver,
        observer: Callable[[np.ndarray, float], np.ndarray],
        task: Task,
        grasp: Grasp,
        controller: str = "diminishing-rigidity",
        **options: Any,
    ) -> None:
        if controller not in CONTROLLERS:
            raise ValueError(
                f"controller must be one of {tuple(CONTROLLERS)}, received {controller!r}"
            )
        known = {f.name for f in fields(ControlOptions)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown control options {unknown}; known: {sorted(known)}")
        if not isinstance(hand_driver, HandDriver):
            raise ValueError(
                f"hand_driver must implement hand.HandDriver, received {type(hand_driver).__name__}"
            )
        _check_observer(observer)
        if not isinstance(task, Task) or not isinstance(grasp, Grasp):
            raise ValueError(
                f"task and grasp must be planner.Task and planner.Grasp, received "
                f"{type(task).__name__} and {type(grasp).__name__}"
            )
        check_grasp_on_object(task, grasp)  # not the grasp of another task
        self.options = ControlOptions(**options)
        self.driver = hand_driver
        self.observer = observer
        self.task = task
        self.grasp = grasp
        opt = self.options
        self.stroke = float(getattr(hand_driver, "stroke", opt.hand.stroke))
        self.radius = float(getattr(hand_driver, "fingertip_radius", 0.5 * opt.hand.finger_width))
        #: ``k`` (1/mm) and the step's ridge (mm) in use: the options' where given, else
        #: for the driver's fingertips (a workcell with other fingers than the options'
        #: default hand), twice their radius standing for the finger width.
        self.stiffness = opt.stiffness_for(2.0 * self.radius)
        self.ridge = opt.ridge_for(self.stiffness)
        self.model = (
            CONTROLLERS[controller](self.stiffness, opt.broyden_gain)
            if controller == "adaptive"
            else CONTROLLERS[controller](self.stiffness)
        )
        self.angles = feature_angles(opt.features)
        try:  # the object as the controller sees it: the outermost crossing of each ray
            seen = polar_features(task.initial, task.centre, self.angles)
        except ValueError as exc:
            raise ValueError(
                f"the task's object: {exc}; the controller's polar features need every ray "
                f"from the palm centre to cross it (centre the object on the palm)"
            ) from None
        #: Farthest the object's contour lies from what its polar features show, mm.
        self.feature_gap = float(nearest_on_contour(task.initial, seen)[0].max())
        # the target's ray crossings, for the polar correspondence only
        self.goal = (
            polar_features(task.target, task.centre, self.angles)
            if opt.correspondence == "polar"
            else None
        )
        self.push = grasp.push_directions
        self._qp = StepQP() if opt.qp == "cvxpy" else None
        self.step_limit = opt.max_step
        self._target = FixedContour(task.target)

    def fixed_target(self) -> FixedContour:
        """The task's target as a :class:`planner.control.error.FixedContour`: what the
        error and the correspondence need of it alone, computed once per loop (prepared
        again when the task's target no longer has the same points)."""
        if not self._target.holds(self.task.target):
            self._target = FixedContour(self.task.target)
        return self._target

    def feature_note(self) -> str:
        """A sentence for the stopping reason when the object is not star-shaped about
        the palm centre (:attr:`ControlResult.feature_gap` above :data:`FEATURE_GAP_WARN`)."""
        if self.feature_gap <= FEATURE_GAP_WARN:
            return ""
        return (
            f"; note: the object is not star-shaped about the palm centre, its polar "
            f"features cut its concavities by up to {self.feature_gap:.1f} mm, so the "
            f"observed error is that of their outline, not of the object"
        )

    def _verdict(self, lost: bool, why: str, error: float) -> tuple[str, str] | None:
        """Stop code and reason for a lost grasp or an error within tolerance, else None."""
        if lost:
            return "grasp-lost", f"the hand reports the grasp lost: {why or 'no reason given'}"
        if error < self.options.tolerance:
            return (
                "tolerance",
                f"error {error:.3f} mm below the tolerance {self.options.tolerance} mm",
            )
        return None

    def _observe(self, tips: np.ndarray) -> np.ndarray:
        contour = np.asarray(self.observer(tips, self.radius), dtype=np.float64)
        if contour.ndim != 2 or contour.shape[1] != 2 or contour.shape[0] < 3:
            raise ValueError(
                f"the observer must return an (N, 2) contour, returned {contour.shape}"
            )
        bad = int(np.count_nonzero(~np.isfinite(contour).all(axis=1)))
        if bad:
            raise ValueError(
                f"the observer returned NaN or infinite coordinates at {bad} of "
                f"{contour.shape[0]} contour points"
            )
        return contour

    def step_command(
        self, features: np.ndarray, tips: np.ndarray, contour: np.ndarray, travel: np.ndarray
    ) -> tuple[np.ndarray, dict[str, float]]:
        """The next finger displacements for the current observation.

        Parameters
        ----------
        features : ndarray, shape (M, 2)
            Current feature points, mm.
        tips : ndarray, shape (3, 2)
            Fingertip centres, mm.
        contour : ndarray, shape (N, 2)
            Observed contour, mm.
        travel : ndarray, shape (3,)
            Finger travels, mm.

        Returns
        -------
        command : ndarray, shape (3,)
            Displacements, mm, within the step's bounds.
        seconds : dict of str to float
            Time of the ``jacobian`` part, of the step's share of ``correspondence``
            (the desired displacements) and of the ``qp``.
        """
        opt = self.options
        t0 = time.perf_counter()
        jac = self.model.jacobian(features, contacts_on_contour(contour, tips), self.push)
        t1 = time.perf_counter()
        residuals = (
            closest_point_residuals(features, self.fixed_target())
            if opt.correspondence == "closest"
            else polar_residuals(features, self.goal)
        )
        t2 = time.perf_counter()
        hessian, rhs = normal_equations(
            residuals.stack(jac), residuals.displacement, residuals.weights, opt.gain, self.ridge
        )
        lo, hi = step_bounds(travel, self.stroke, self.step_limit, opt.retract)
        if self._qp is None:
            command = solve_step_fast(hessian, rhs, lo, hi)
        else:
            command = self._qp.solve(hessian, rhs, lo, hi)
        t3 = time.perf_counter()
        return command, {"jacobian": t1 - t0, "correspondence": t2 - t1, "qp": t3 - t2}

    def run(self, callback: Callable[[ControlStep], None] | None = None) -> ControlResult:
        """Run the loop until a stopping rule fires.

        Parameters
        ----------
        callback : callable, optional
            Called with a :class:`ControlStep` after every observation (step 0 first).

        Returns
        -------
        ControlResult
        """
        opt = self.options
        self.step_limit = opt.max_step
        trace = _Trace(self, callback)
        best, best_step = trace.errors[0], 0
        plural = "" if opt.max_steps == 1 else "s"
        stop, reason = "budget", f"step budget of {opt.max_steps} step{plural} used"
        for step in range(1, opt.max_steps + 2):
            verdict = self._verdict(trace.lost, trace.why, trace.errors[-1])
            if verdict is not None:
                stop, reason = verdict
                break
            if step > opt.max_steps:
                break
            command, seconds = self.step_command(
                trace.features, trace.tips, trace.contour, trace.travels[-1]
            )
            largest = float(np.abs(command).max())
            if largest < opt.min_command:
                stop = "no-step"
                why = (
                    f"the trust region's step limit ({self.step_limit:.3g} mm) fell below "
                    f"min_command after steps that made the error grow"
                    if self.step_limit < opt.min_command
                    else "every finger that could help is at a bound, or no push reduces "
                    f"the error (step limit {self.step_limit:.3g} mm)"
                )
                reason = (
                    f"the step QP commands no motion (largest {largest:.3g} mm, below "
                    f"min_command {opt.min_command:g} mm): {why}"
                )
                break
            ended = trace.advance(command, seconds)
            if ended is None and opt.trust_region:
                grew = trace.errors[-1] > trace.errors[-2]
                self.step_limit = (
                    0.5 * self.step_limit if grew else min(2.0 * self.step_limit, opt.max_step)
                )
            trace.record_limit(self.step_limit)
            if ended is not None:
                stop, reason = ended
                break
            error = trace.errors[-1]
            if error < best - opt.min_improvement:
                best, best_step = error, step
            elif step - best_step >= opt.patience:
                # a lost grasp (or the tolerance) reported after this step comes first
                stop, reason = self._verdict(trace.lost, trace.why, error) or (
                    "stalled",
                    f"no improvement of the best error ({best:.3f} mm, step {best_step}) by "
                    f"{opt.min_improvement} mm for {opt.patience} "
                    f"step{'' if opt.patience == 1 else 's'}",
                )
                break
        kept = int(np.argmin(trace.errors))
        if (
            opt.retract
            and stop in ("stalled", "no-step", "budget")
            and not trace.lost
            and trace.errors[-1] > trace.errors[kept] + opt.min_improvement
        ):
            stop, reason = self._return_to(trace, kept, stop, reason)
        return trace.result(stop, reason)

    def _return_to(self, trace: _Trace, kept: int, stop: str, reason: str) -> tuple[str, str]:
        """Move back to the travels of observation ``kept``, in moves of at most ``max_step``.

        At most ``ceil(distance / max_step) + 2`` moves; the return ends early when a
        move brings the fingers no closer (by ``min_command``), when a move fails or
        nothing is observed after it, or when the hand reports the grasp lost.

        Returns
        -------
        tuple of str
            The stop code (the loop's, or ``hand-error`` / ``observation-lost`` /
            ``grasp-lost`` when the return ended so) and the reason, extended.
        """
        opt = self.options
        target = trace.travels[kept]
        where = f"the travels of step {kept}"
        left = float(np.abs(target - trace.travels[-1]).max())
        moves = int(np.ceil(left / opt.max_step)) + 2
        for _ in range(moves):
            command = np.clip(target - trace.travels[-1], -opt.max_step, opt.max_step)
            ended = trace.advance(command, {"jacobian": 0.0, "qp": 0.0}, returning=True)
            trace.record_limit(opt.max_step)
            if ended is not None:
                return ended[0], f"{reason}; while returning to {where}: {ended[1]}"
            if trace.lost:
                code, words = self._verdict(True, trace.why, trace.errors[-1])
                return code, f"{reason}; while returning to {where}, {words}"
            now = float(np.abs(target - trace.travels[-1]).max())
            if now < opt.min_command:
                return stop, f"{reason}; returned to {where}, error now {trace.errors[-1]:.3f} mm"
            if now > left - opt.min_command:
                why = "(the hand did not come closer)"
                break
            left = now
        else:  # every move came closer, none got there
            why = f"after {moves} return moves, the most it makes"
        return stop, (
            f"{reason}; the return to {where} stopped {left:.3g} mm short {why}, error now "
            f"{trace.errors[-1]:.3f} mm"
        )


class _Trace:
    """What a loop has observed and done: the rows of its :class:`ControlResult`.

    Created with the first observation (before any move); :meth:`advance` moves the
    hand, observes, tells the controller's model what the move did, and records it.
    """

    def __init__(
        self, ctrl: ShapeController, callback: Callable[[ControlStep], None] | None
    ) -> None:
        self.ctrl, self.callback = ctrl, callback
        driver = ctrl.driver
        self.tips = np.asarray(driver.fingertips(), dtype=np.float64)
        self.contour = ctrl._observe(self.tips)
        self.features = polar_features(self.contour, ctrl.task.centre, ctrl.angles)
        self.hidden = self._hidden(self.features, self.tips)
        status, normal, tangential, self.lost, self.why = _contact_report(driver)
        self.errors = [contour_error(self.contour, ctrl.fixed_target())]
        self.travels = [np.asarray(driver.positions(), dtype=np.float64)]
        self.contours, self.fingertips = [self.contour], [self.tips]
        self.status, self.normal, self.tangential = [status], [normal], [tangential]
        self.commands: list[np.ndarray] = []
        self.returning: list[bool] = []
        self.limits: list[float] = []
        self.timing: dict[str, list[float]] = {p: [] for p in PARTS}
        if callback is not None:
            callback(ControlStep(0, self.errors[0], self.travels[0], np.zeros(3), status))

    def advance(
        self, command: np.ndarray, seconds: dict[str, float], returning: bool = False
    ) -> tuple[str, str] | None:
        """Move by ``command``, observe, update the model and record the step.

        ``returning`` marks a move of the return to the best travels.

        Returns
        -------
        tuple of str or None
            ``(stop, reason)`` when the move failed or nothing could be observed after
            it, else None.
        """
        ctrl, driver = self.ctrl, self.ctrl.driver
        t0 = time.perf_counter()
        failure = None
        try:
            driver.move(command)
        except (ValueError, RuntimeError) as exc:  # a refused or failed move
            failure = f"the hand could not complete the move {np.round(command, 3)}: {exc}"
        t1 = time.perf_counter()
        travel = np.asarray(driver.positions(), dtype=np.float64)
        new_tips = np.asarray(driver.fingertips(), dtype=np.float64)
        try:  # the observation and its error: a contour the error refuses is none
            contour = ctrl._observe(new_tips)
            t2 = time.perf_counter()
            error = contour_error(contour, ctrl.fixed_target())
        except (ValueError, RuntimeError) as exc:  # no frame, or the tracking failed
            self.lost, self.why = _contact_report(driver)[3:]
            if self.lost:
                code, words = ctrl._verdict(True, self.why, self.errors[-1])
                return code, f"{words}; no observation after the move: {exc}"
            return (
                "observation-lost",
                f"no observation after the move {np.round(command, 3)}: {exc}",
            )
        waited = float(getattr(ctrl.observer, "frame_seconds", 0.0))
        new_features = polar_features(contour, ctrl.task.centre, ctrl.angles, self.features)
        new_hidden = self._hidden(new_features, new_tips)
        seen = ~(self.hidden | new_hidden)
        moved = travel - self.travels[-1]  # what the hand did, not what was asked
        if np.abs(moved).max() > 0.0:
            ctrl.model.observe(new_features - self.features, moved, seen)
        t3 = time.perf_counter()
        self.features, self.tips, self.contour = new_features, new_tips, contour
        self.hidden = new_hidden
        status, normal, tangential, self.lost, self.why = _contact_report(driver)
        self.commands.append(command)
        self.returning.append(returning)
        self.errors.append(error)
        self.travels.append(travel)
        self.contours.append(contour)
        self.fingertips.append(new_tips)
        self.status.append(status)
        self.normal.append(normal)
        self.tangential.append(tangential)
        for part, value in (
            ("tracking", t2 - t1 - waited),
            ("correspondence", t3 - t2 + seconds.get("correspondence", 0.0)),
            ("jacobian", seconds["jacobian"]),
            ("qp", seconds["qp"]),
            ("hand", t1 - t0),
            ("frame", waited),
        ):
            self.timing[part].append(value)
        if self.callback is not None:
            self.callback(ControlStep(len(self.commands), error, travel, command, status))
        return None if failure is None else ("hand-error", failure)

    def _hidden(self, features: np.ndarray, tips: np.ndarray) -> np.ndarray:
        """The features the fingertips hide (kept with them: a step's features are the
        next step's previous ones)."""
        ctrl = self.ctrl
        return hidden_by_fingertips(features, tips, ctrl.radius, ctrl.options.mask_margin)

    def record_limit(self, limit: float) -> None:
        """The step limit after the last recorded step (none when the move was not observed)."""
        self.limits.extend([limit] * (len(self.commands) - len(self.limits)))

    def result(self, stop: str, reason: str) -> ControlResult:
        """The :class:`ControlResult` of what was recorded."""
        return ControlResult(
            controller=self.ctrl.model.name,
            errors=np.asarray(self.errors),
            travels=np.asarray(self.travels),
            commands=np.asarray(self.commands).reshape(-1, 3),
            status=self.status,
            normal_force=np.asarray(self.normal),
            tangential_force=np.asarray(self.tangential),
            timings={p: np.asarray(v) for p, v in self.timing.items()},
            contours=self.contours,
            fingertips=np.asarray(self.fingertips),
            step_limits=np.asarray(self.limits),
            returning=np.asarray(self.returning, dtype=bool),
            stop=stop,
            reason=reason + self.ctrl.feature_note(),
            feature_gap=self.ctrl.feature_gap,
        )
