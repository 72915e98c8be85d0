"""Tests of `common.search.hypervolume` on hand-computed sets."""
from __future__ import annotations

import numpy as np
import pytest

from common.search.hypervolume import Normalisation, hv_approx, hypervolume, normalise, shared_bounds


def test_2d_hand_computed() -> None:
    """Points (0,1) (0.5,0.5) (1,0) in [0,1]^2 after normalisation, reference (1,1): only the
    middle point adds volume, 0.5 x 0.5 = 0.25. Bounds are the ideal and nadir of the set."""
    front = np.array([[10.0, 30.0], [15.0, 25.0], [20.0, 20.0]])
    bounds = shared_bounds([front], reference=1.0)
    assert bounds is not None
    np.testing.assert_allclose(bounds.ideal, [10, 20])
    np.testing.assert_allclose(bounds.nadir, [20, 30])
    assert hypervolume(front, bounds) == pytest.approx(0.25)


def test_reference_1_1_is_the_default_and_reports_a_fraction_of_its_box() -> None:
    """The default reference point is 1.1 and the value is the dominated fraction of the box
    [0, 1.1]^M: the normalised points (0,1) (0.5,0.5) (1,0) have boxes 0.11, 0.36 and 0.11,
    pairwise overlaps 0.06, 0.06 and 0.01 and a triple overlap 0.01, so 0.46 of 1.21. A plan
    worst in one objective (at the nadir, 1) still adds volume, unlike with reference 1."""
    front = np.array([[10.0, 30.0], [15.0, 25.0], [20.0, 20.0]])
    bounds = shared_bounds([front])
    assert bounds is not None and bounds.reference == pytest.approx(1.1)
    assert hypervolume(front, bounds) == pytest.approx(0.46 / 1.21)
    assert hypervolume(front[[0]], bounds) == pytest.approx(0.1 * 1.1 / 1.21)  # 0 at reference 1
    assert hypervolume(front[[0]], shared_bounds([front], reference=1.0)) == 0.0


def test_3d_hand_computed() -> None:
    """Normalised points (0.5,0.5,0.5) and (0,0.75,0.75) with reference 1: boxes 0.125 and
    0.0625, overlap 0.5 x 0.25 x 0.25 = 0.03125 -> 0.15625."""
    bounds = Normalisation(np.zeros(3), np.full(3, 2.0), reference=1.0)
    front = np.array([[1.0, 1.0, 1.0], [0.0, 1.5, 1.5]])
    assert hypervolume(front, bounds) == pytest.approx(0.125 + 0.0625 - 0.03125)
    assert hv_approx(front, bounds) == pytest.approx(0.15625, rel=1e-9)  # exact in 3-D


def test_shared_bounds_from_union() -> None:
    """The bounds of two runs are the ideal and nadir of the union of both fronts; a run scores
    less than the other when dominated by it."""
    run_a = np.array([[0.0, 1.0], [1.0, 0.0]])
    run_b = np.array([[0.5, 2.0], [2.0, 0.5]])
    bounds = shared_bounds([run_a, run_b], reference=1.0)
    assert bounds is not None
    np.testing.assert_allclose(bounds.ideal, [0, 0])
    np.testing.assert_allclose(bounds.nadir, [2, 2])
    # a: (0,.5) (.5,0) -> 1*0.5 + 0.5*0.5 = 0.75 ; b: (.25,1) (1,.25) -> 0.
    assert hypervolume(run_a, bounds) == pytest.approx(0.75)
    assert hypervolume(run_b, bounds) == 0.0


def test_no_valid_plan_scores_zero() -> None:
    """A run without valid plans (empty front) scores 0, also with no bounds at all."""
    bounds = Normalisation(np.zeros(2), np.ones(2))
    assert hypervolume(np.zeros((0, 2)), bounds) == 0.0
    assert hypervolume(np.zeros((0, 2)), None) == 0.0
    assert shared_bounds([np.zeros((0, 7))]) is None
    assert hv_approx(np.zeros((0, 7)), bounds) == 0.0


def test_degenerate_objective() -> None:
    """An objective equal for every plan (ideal == nadir) maps to 0 and leaves the volume of
    the others: here 2-D set (0,1) (.5,.5) (1,0) plus a constant third objective -> 0.25; a single
    plan scores 1."""
    front = np.array([[10.0, 30.0, 7.0], [15.0, 25.0, 7.0], [20.0, 20.0, 7.0]])
    bounds = shared_bounds([front], reference=1.0)
    assert bounds is not None
    assert np.isfinite(normalise(front, bounds)).all()
    assert hypervolume(front, bounds) == pytest.approx(0.25)
    single = np.array([[3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]])
    assert hypervolume(single, shared_bounds([single], reference=1.0)) == pytest.approx(1.0)


def test_hv_approx_close_to_exact_in_7d() -> None:
    """The approximation (progress only) is within a few percent of the exact value in 7-D."""
    rng = np.random.default_rng(0)
    x = rng.random((40, 7))
    x = x / np.linalg.norm(x, axis=1, keepdims=True)
    bounds = Normalisation(np.zeros(7), np.ones(7), reference=1.0)
    exact = hypervolume(x, bounds)
    assert exact > 0
    assert hv_approx(x, bounds, n_samples=2**14) == pytest.approx(exact, rel=0.05)
