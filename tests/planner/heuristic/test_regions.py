"""Grasp regions (III-D): distance map, threshold, pull elimination, sub-regions, association."""

import numpy as np
import pytest

from experiments.scenarios import ellipse
from hand import BarrettHand
from planner import Task
from planner.geometry import angle_in_interval, perimeter
from planner.heuristic.regions import circular_runs, find_regions, subdivide
from planner.prepared import prepare_task


def test_circular_runs_wrap_around():
    mask = np.array([1, 1, 0, 0, 1, 0, 1, 1], bool)
    runs = circular_runs(mask)
    assert sorted(map(list, runs)) == [[4], [6, 7, 0, 1]]
    assert circular_runs(np.zeros(5, bool)) == []
    assert list(circular_runs(np.ones(4, bool))[0]) == [0, 1, 2, 3]


def test_subdivide_disjoint_and_overlapping():
    run = np.arange(100)
    pieces = subdivide(run, 25, "disjoint")
    assert [p.size for p in pieces] == [25, 25, 25, 25]
    windows = subdivide(run, 20, "overlapping")
    assert all(w.size == 20 for w in windows)
    assert windows[0][0] == 0 and windows[-1][-1] == 99
    assert len(windows) == 9
    with pytest.raises(ValueError):
        subdivide(run, 20, "bogus")


def test_distance_map_threshold_and_push_elimination():
    # Object ellipse 44 x 40 toward a target longer in y: the y ends need pulling.
    task = Task(ellipse(44.0, 40.0), ellipse(30.0, 48.0))
    prep = prepare_task(task)
    hand = BarrettHand()
    reg = find_regions(prep, hand.finger_width)
    assert reg.threshold == pytest.approx(prep.distance_target.mean())
    assert len(reg) >= 3 and reg.pull_runs
    for idx in reg.target_idx:
        assert np.all(prep.distance_target[idx] > reg.threshold)
        assert not np.any(prep.pull_target[idx])
        # Regions are the push sides: |x| > |y| on the target.
        pts = prep.target[idx]
        assert np.all(np.abs(pts[:, 0]) > np.abs(pts[:, 1]))
    for run in reg.pull_runs:
        assert np.all(np.abs(prep.target[run, 1]) > 40.0)


def test_subregions_match_finger_width_and_association_by_polar_angle(tasks):
    task = tasks["sponge-heart"]
    prep = prepare_task(task)
    reg = find_regions(prep, 23.0, subdivision="disjoint")
    per = 23.0 / prep.spacing_target
    sizes = np.array([idx.size for idx in reg.target_idx])
    # Pieces of at most about 1.5 finger widths that tile the push points exactly.
    assert np.all(sizes <= 1.5 * per + 1)
    covered = np.concatenate(reg.target_idx)
    assert covered.size == np.unique(covered).size
    push = (prep.distance_target > reg.threshold) & ~prep.pull_target
    assert set(covered) == set(np.flatnonzero(push))
    for i, ini in enumerate(reg.initial_idx):
        assert np.all(
            angle_in_interval(prep.theta_initial[ini], reg.start[i] - 1e-9, reg.width[i] + 2e-9)
        )
    assert prep.spacing_target == pytest.approx(perimeter(prep.target) / prep.target.shape[0])


def test_threshold_override(tasks):
    prep = prepare_task(tasks["round-heart"])
    high = find_regions(prep, 23.0, threshold=prep.distance_target.max() + 1.0)
    assert len(high) == 0
