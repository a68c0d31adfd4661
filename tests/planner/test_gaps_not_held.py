"""The force-closure (hand) failure, NOT_HELD, of the heuristic cascade and the exhaustive
baseline: candidates pass the friction cones, none is held by the hand's own pushes.

At ``phi = 90 deg`` F1 and F2 push head-on along one line and nothing opposes F3, so no
grasp at that spread is held. A hand whose spread range ends just above 90 deg (the
heuristic) or a sampled spread range of exactly 90 deg (the exhaustive baseline) leaves
only such grasps, and both planners must say so with the NOT_HELD reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from experiments.scenarios import ellipse
from hand import BarrettHand
from planner import GraspArrays, Stage, Task, plan
from planner.heuristic.ranking import NOT_HELD, held_by_hand
from tests.helpers import lp_force_closure

#: A disc squeezed evenly: every direction needs the same push, so the cascade keeps many
#: candidates up to the friction cones whatever F3's direction.
SQUEEZE = Task(ellipse(40.0, 40.0), ellipse(30.0, 30.0))
#: Spreads up to 90 deg + 1 microradian: every accurate grasp is at phi ~ 90 deg.
AT_NINETY = BarrettHand(spread_max=0.5 * np.pi + 1e-6)


def test_heuristic_reports_not_held_when_every_candidate_is_at_ninety_degrees():
    result = plan(SQUEEZE, hand=AT_NINETY)
    assert result.best is None and result.grasps == []
    assert result.failed_stage is Stage.FORCE_CLOSURE_HAND
    # the pipeline names the last attempt's stage and its reason (after the first one's)
    assert f"{Stage.FORCE_CLOSURE_HAND}: {NOT_HELD}" in result.reason
    funnel = result.funnel
    assert funnel[Stage.FRICTION_CONES] > 0  # candidates reached the test ...
    assert funnel[Stage.FORCE_CLOSURE_HAND] == 0  # ... and none was held
    assert Stage.RANKING not in funnel or funnel[Stage.RANKING] == 0
    # the branch and bound found no stable grasp, so it evaluated every triple
    assert result.details.pruned_triples == 0


def test_heuristic_not_held_is_the_spread_limit_the_default_hand_plans_the_task():
    result = plan(SQUEEZE)
    assert result.best is not None, result.reason
    assert all(g.phi > np.radians(90.0) for g in result.grasps)
    assert all(lp_force_closure(g.contacts, g.normals, BarrettHand().mu) for g in result.grasps)


def test_exhaustive_reports_not_held_at_a_spread_of_exactly_ninety_degrees():
    result = plan(SQUEEZE, method="exhaustive", phi_min_deg=90.0, phi_max_deg=90.0)
    assert result.best is None
    assert result.failed_stage is Stage.FORCE_CLOSURE_HAND
    assert result.reason == f"{Stage.FORCE_CLOSURE_HAND}: {NOT_HELD}"
    funnel = result.funnel
    assert funnel[Stage.FRICTION_CONES] > 0 and funnel[Stage.FORCE_CLOSURE_HAND] == 0


def test_exhaustive_one_degree_more_spread_is_held():
    # the same task with 90 and 91 deg sampled: only the 91 deg grasps survive
    result = plan(SQUEEZE, method="exhaustive", phi_min_deg=90.0, phi_max_deg=91.0)
    assert result.best is not None, result.reason
    assert all(g.phi == pytest.approx(np.radians(91.0)) for g in result.grasps)
    assert result.funnel[Stage.FORCE_CLOSURE_HAND] < result.funnel[Stage.FRICTION_CONES]


def _disc_grasp(hand: BarrettHand, phi: float, radius: float = 40.0) -> GraspArrays:
    """One Barrett grasp of a disc of ``radius`` mm centred on the palm, F3 along +x:
    each contact where its path from the convergence point leaves the disc."""
    paths = hand.finger_paths(np.array([0.0]), np.array([phi]), np.zeros(2))
    conv, d = paths.convergence[0], paths.directions[0]
    # |conv + s d| = radius, s > 0
    b = d @ conv
    s = -b + np.sqrt(b * b - (conv @ conv - radius * radius))
    contacts = conv + s[:, None] * d
    normals = -contacts / radius
    beta = np.arccos(np.clip(np.einsum("fd,fd->f", -d, normals), -1.0, 1.0))
    return GraspArrays(
        theta_c=np.array([0.0]),
        phi=np.array([phi]),
        convergence=conv[None],
        contacts=contacts[None],
        normals=normals[None],
        beta=beta[None],
        distance=np.zeros(1),
        curvature=np.zeros(1),
        centre_offset=np.zeros(1),
        regions=np.full((1, 3), -1),
    )


def test_held_by_hand_refuses_ninety_degrees_and_holds_a_wider_spread():
    hand = BarrettHand()
    at_ninety = _disc_grasp(hand, 0.5 * np.pi)
    wider = _disc_grasp(hand, np.radians(120.0))
    for grasp in (at_ninety, wider):
        assert np.all(grasp.beta < hand.friction_angle)  # both pass the friction cones
        # free friction forces would hold both: only the push directions tell them apart
        assert lp_force_closure(grasp.contacts[0], grasp.normals[0], hand.mu)
    assert not held_by_hand(at_ninety, hand)[0]
    assert held_by_hand(wider, hand)[0]
