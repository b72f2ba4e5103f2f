"""The dense Hermite solve's thread policy: BLAS on one thread from a size on.

Why (issue 17): OpenBLAS's two-thread dsysv collapses when another process
holds the other core; the figures are printed by
``tests/benchmarks/bench_rbf.py solve [--busy]``. These tests hold the policy
and that it changes no weight.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg
from threadpoolctl import threadpool_info, threadpool_limits

from geoml_math import GeomlWarning
from geoml_math.rbf import _dense
from tests.test_rbf import fibonacci_sphere

pytestmark = pytest.mark.tf


def blas_threads():
    return {i["filepath"]: i["num_threads"] for i in threadpool_info()}


@pytest.fixture
def spy(monkeypatch):
    """Record the BLAS threads each dsysv call saw."""
    seen = []
    real = scipy.linalg.lapack.dsysv

    def dsysv(*args, **kwargs):
        seen.append(max(i["num_threads"] for i in threadpool_info()))
        return real(*args, **kwargs)

    monkeypatch.setattr(scipy.linalg.lapack, "dsysv", dsysv)
    return seen


def system(n):
    """A Hermite system of n sphere points with normals, (4n + 4) unknowns."""
    u = fibonacci_sphere(n)
    a = _dense.assemble(u, u, "cubic")
    b = np.concatenate([np.zeros(n), u.reshape(-1), np.zeros(4)])
    return a, b


def test_a_large_system_is_factored_with_blas_on_one_thread(spy):
    a, b = system(250)  # 1004 unknowns
    assert a.shape[0] >= _dense.ONE_THREAD_FROM
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        _dense.solve_dense(lambda: a.copy(order="F"), b)
        assert blas_threads() == before  # restored afterwards
    assert spy == [1]


def test_a_small_system_keeps_the_callers_threads(spy):
    a, b = system(40)
    with threadpool_limits(limits=2, user_api="blas"):
        _dense.solve_dense(lambda: a.copy(order="F"), b)
    assert spy == [2]


def test_the_weights_are_those_of_the_unlimited_solve(monkeypatch):
    a, b = system(250)
    held = _dense.solve_dense(lambda: a.copy(order="F"), b)
    monkeypatch.setattr(_dense, "ONE_THREAD_FROM", 10**9)
    free = _dense.solve_dense(lambda: a.copy(order="F"), b)
    np.testing.assert_allclose(held, free, rtol=1e-10, atol=1e-12)
    reference = scipy.linalg.solve(a, b, assume_a="sym")
    np.testing.assert_allclose(held, reference, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(a @ held, b, atol=1e-9)


def test_hermite_fits_are_unchanged_by_the_policy(monkeypatch):
    from geoml_math.rbf import HermiteRBF

    u = fibonacci_sphere(250)
    pts = np.array([5.5e5, 6.0e6, 1.2e3]) + 50.0 * u
    held = HermiteRBF(pts, normals=u)
    monkeypatch.setattr(_dense, "ONE_THREAD_FROM", 10**9)
    free = HermiteRBF(pts, normals=u)
    for name in ("_alpha", "_beta", "_drift"):
        w = getattr(free, name)  # threaded BLAS sums in another order
        np.testing.assert_allclose(
            getattr(held, name), w, rtol=0, atol=1e-7 * np.abs(w).max()
        )
    probe = pts + np.random.default_rng(2).normal(scale=20.0, size=pts.shape)
    va, ga = held.evaluate(probe)
    vb, gb = free.evaluate(probe)
    np.testing.assert_allclose(va, vb, rtol=0, atol=1e-9 * 50.0)
    np.testing.assert_allclose(ga, gb, rtol=0, atol=1e-9)


def test_a_singular_large_system_still_warns_of_its_fallback(spy):
    # the warning raised as an error: the least-squares fallback itself (a
    # second of gelsd at this size) is tested on small systems elsewhere
    size = _dense.ONE_THREAD_FROM
    a = np.eye(size)
    a[-1, -1] = 0.0  # a zero pivot
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(GeomlWarning, match="singular: pivot .* falling back"):
                _dense.solve_dense(lambda: a.copy(order="F"), np.ones(size))
        assert blas_threads() == before
    assert spy == [1]


def test_an_ill_conditioned_large_system_warns_with_its_condition():
    size = _dense.ONE_THREAD_FROM
    a = np.diag(np.geomspace(1.0, 1e-20, size))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(GeomlWarning, match="ill-conditioned, reciprocal"):
            _dense.solve_dense(lambda: a.copy(order="F"), np.ones(size))
