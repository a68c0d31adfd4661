"""Algorithm 1 (vectorised) and its robust interval variant."""

import numpy as np
import pytest

from planner.heuristic.algorithm1 import algorithm1, all_triples, interval_triples, literal_triples

D = np.radians


def test_algorithm1_known_answers():
    theta = D(
        np.array(
            [[0.0, 120.0, 240.0], [90.0, 0.0, 180.0], [0.0, 10.0, 200.0], [350.0, 100.0, 240.0]]
        )
    )
    valid, central, theta_c, phi = algorithm1(theta, D(5.0))
    assert list(valid) == [True, True, False, True]
    assert phi[0] == pytest.approx(D(120.0))
    # theta_1 = 90 deg is 90 deg from both others: it is F3.
    assert (
        central[1] == 0
        and theta_c[1] == pytest.approx(D(90.0))
        and phi[1] == pytest.approx(D(90.0))
    )
    # Separations folded past 180 deg: 350 -> 100 is 110, 350 -> 240 is 110.
    assert central[3] == 0 and phi[3] == pytest.approx(D(110.0))


def test_algorithm1_tolerance_is_strict():
    theta = D(np.array([[0.0, 100.0, 250.0]]))  # separations 100, 110, 150
    assert not algorithm1(theta, D(9.999))[0][0]
    assert algorithm1(theta, D(10.001))[0][0]


def test_literal_triples_roles_f1_clockwise_of_f3():
    mid = D(np.array([90.0, 200.0, 340.0, 10.0]))
    width = D(np.full(4, 20.0))
    tr = literal_triples(mid, width)
    assert tr.tested == 4 and len(tr) >= 1
    for f1, f2, f3, tc in zip(tr.f1, tr.f2, tr.f3, tr.theta_c, strict=True):
        assert np.sin(mid[f1] - tc) < 0 < np.sin(mid[f2] - tc)
        assert tc == pytest.approx(mid[f3])


def test_interval_variant_accepts_what_centres_miss():
    # Centres at 0, 130, 250: separations 130, 110 (from 0), so Algorithm 1 with a
    # 5 deg tolerance rejects, but fingers can sit 10 deg inside 40 deg-wide regions.
    mid = D(np.array([0.0, 130.0, 250.0]))
    width = D(np.full(3, 40.0))
    assert not algorithm1(mid[None], D(5.0))[0][0]
    tr = interval_triples(mid, width)
    assert len(tr) >= 1
    assert np.any(tr.f3 == 0)
    k = int(np.flatnonzero(tr.f3 == 0)[0])
    assert tr.phi_max[k] >= D(120.0)
    # Regions too narrow to absorb the asymmetry are rejected.
    assert len(interval_triples(mid, D(np.full(3, 4.0)))) == 0


def test_all_triples_count():
    assert all_triples(6).shape == (20, 3)
    assert all_triples(2).shape == (0, 3)
