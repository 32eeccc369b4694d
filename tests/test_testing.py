"""sphverify.testing: the helpers pass on what converges and fail, with the table of N, error
and order, on what does not."""

import math

import numpy as np
import pytest

import sphverify.testing
from sphverify.testing import (assert_converges, assert_in_band, assert_matches_reference,
                               convergence_table, measure)
from sphverify.verify import fit_order


def test_skfem_p1_on_the_robin_slab_is_second_order():
    # P1 Galerkin: L2 error O(h^2) (the scene's band for skfem is 2 +- 0.2); the order it
    # returns is the least-squares fit of the errors it measured (the runs are deterministic)
    fitted = assert_converges("slab-robin", "skfem", [8, 16, 32], order=2.0, tol=0.2)
    ns, errors = measure("slab-robin", "skfem", [8, 16, 32])
    assert fitted == pytest.approx(fit_order(ns, errors).order, rel=1e-12)


def test_a_wrong_order_fails_with_the_table():
    with pytest.raises(AssertionError) as err:
        assert_converges("slab-robin", "skfem", [8, 16], order=1.0, tol=0.2)
    lines = str(err.value).splitlines()
    assert lines[0].startswith("skfem on slab-robin: fitted l2 order 2.")
    assert lines[0].endswith("is outside 1 +- 0.2")
    assert lines[1].split() == ["N", "error", "order"]
    assert [line.split()[0] for line in lines[2:]] == ["8", "16"]
    assert lines[2].split()[2] == "-" and 1.8 < float(lines[3].split()[2]) < 2.2


def test_an_error_bound_fails_naming_the_resolutions_above_it():
    # fipy-naive is first order (boundary face value half a cell inside): its error at 8
    # cells is of order 1e-2, far above 1e-6
    with pytest.raises(AssertionError, match=r"l2 error above 1.000e-06 at N = \[8\]\n +N"):
        assert_matches_reference("slab-robin", "fipy-naive", 8, max_error=1e-6)


def test_the_exact_method_has_no_order_to_fit():
    with pytest.raises(AssertionError, match="a zero error has no order"):
        assert_converges("slab-robin", "exact", [8, 16], order=2.0, tol=0.1)


@pytest.mark.parametrize("call, message", [
    (lambda: assert_converges("slab-robin", "skfem", [8], 2.0, 0.2), "at least two resolutions"),
    (lambda: assert_converges("slab-robin", "skfem", [8, 1], 2.0, 0.2),
     r"resolutions must be integers >= 2, got \[8, 1\]"),
    (lambda: assert_converges("slab-robin", "skfem", [8, 16], 2.0, -1), "tol must be non-negative"),
    (lambda: assert_matches_reference("slab-robin", "skfem", 8, 0.0), "max_error must be positive"),
    (lambda: assert_converges("no-scene", "skfem", [8, 16], 2.0, 0.2), "unknown scene 'no-scene'"),
    (lambda: measure("slab-robin", "skfem", [8], norm="L2"),
     "unknown norm 'L2'; known norms: l1, l2, linf"),
])
def test_bad_arguments_name_the_bad_value(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_the_table_gives_local_orders():
    text = convergence_table([10, 20, 40], [1e-2, 2.5e-3, 1.25e-3])
    assert [line.split()[2] for line in text.splitlines()[1:]] == ["-", "2.00", "1.00"]


def test_in_band_uses_the_scenes_band():
    # skfem's band on the slab: 2 +- 0.2, finest error below 1e-4, over 8..64 cells; it
    # raises when the band is missed
    assert_in_band("slab-robin", "skfem")


def test_in_band_fails_naming_the_band_and_its_reason():
    # ten time steps (the quick preview's) leave a time error that flattens the order
    with pytest.raises(AssertionError, match=r"order 1\.\d\d outside 2 \+- 0\.2.*P1 Galerkin"):
        assert_in_band("slab-robin", "skfem", {"n_steps": 10}, quick=True)


def test_in_band_needs_a_band():
    with pytest.raises(ValueError, match="scene 'bar-steady' states no band for method 'exact'"):
        assert_in_band("bar-steady", "exact")


@pytest.mark.parametrize("resolutions", [np.array([16, 8]), [np.int64(8), 16], np.int32(8)])
def test_numpy_integers_are_resolutions(resolutions):
    ns, errors = measure("slab-robin", "exact", resolutions)
    assert ns == sorted({int(n) for n in np.atleast_1d(resolutions)}) and len(errors) == len(ns)
    assert all(type(n) is int for n in ns)


def test_a_nan_error_is_named_not_taken_for_zero(monkeypatch):
    monkeypatch.setattr(sphverify.testing, "measure",
                        lambda *args, **kwargs: ([8, 16], [1e-2, math.nan]))
    with pytest.raises(AssertionError, match=r"l2 error is not finite \(NaN or inf\) at "
                                             r"N = \[16\]\n +N"):
        assert_converges("slab-robin", "skfem", [8, 16], order=2.0, tol=0.2)
