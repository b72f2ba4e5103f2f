"""The Hermite RBF system in NumPy / LAPACK: what HermiteRBF fits with.

The twin of :mod:`geoml_math.rbf._tf_system` (same unknowns, same matrix, see
its notes for the kernel), kept because LAPACK's symmetric indefinite solver
(``?sysv``) has no TensorFlow counterpart and factors the matrix in place. The
tests check that the two give the same weights.
"""

from __future__ import annotations

import contextlib
import functools
import warnings

import numpy as np

from geoml_math._warnings import GeomlWarning

__all__ = ["assemble", "one_blas_thread", "solve_dense", "solve_min_norm_drift"]

#: Systems of at least this many unknowns are factored with BLAS on one thread.
#: Below, a factorisation takes a fraction of a second either way, and the
#: many small fits of max_error and of partition patches keep their threads.
ONE_THREAD_FROM = 1000


def one_blas_thread():
    """A context holding BLAS to one thread (threadpoolctl), or doing nothing.

    Why the dense factorisation runs on one thread (issue 17; figures from
    ``tests/benchmarks/bench_rbf.py solve --quick --once [--busy]`` on 2
    cores shared with other jobs, 6,672 unknowns, wall / CPU seconds beside
    SciPy's RBFInterpolator fit of 5,000 values in the same run): OpenBLAS's
    two-thread ``dsysv`` collapses as soon as another process holds a core,
    since each Bunch-Kaufman panel ends at a barrier that waits for a
    descheduled thread: 145 s / 49 s CPU (19x RBFInterpolator) and, with a
    process burning the other core, 294 s / 59 s (14x), against 29-44 s /
    5.6-6.7 s CPU (1.5-2.2x; 1.9x busy) on one thread. LU (``dgesv``) on two
    threads degrades far less (23 s / 6.8 s CPU, 3.0x; busy 57 s, 2.7x) but
    does twice the arithmetic of LDL^T, so it can only tie one-thread LDL^T
    on a quiet machine and loses when the other core is taken; it would change
    the factorisation the condition estimate and the fallback rest on. One
    thread keeps ``dsysv`` and its weights and is never the collapse.
    """
    controller = _controller()
    if controller is None:  # pragma: no cover - threadpoolctl not installed
        return contextlib.nullcontext()
    return controller.limit(limits=1, user_api="blas")


@functools.cache
def _controller():
    """threadpoolctl's view of the BLAS libraries, found once (or None).

    ``threadpool_limits`` looks for the libraries at every call (23 ms
    measured on a loaded machine, against 0.2 ms for a controller's limit).
    """
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:  # pragma: no cover - a test (and scikit-learn) dependency
        return None
    import scipy.linalg  # noqa: F401 (loads SciPy's OpenBLAS, so it is found)

    return ThreadpoolController()


def _np_phi(r, basis):
    if basis == "cubic":
        return r * r * r
    if basis == "thin_plate":
        with np.errstate(divide="ignore", invalid="ignore"):
            out = r * r * np.log(r)
        out[r == 0] = 0.0
        return out
    return r


def assemble(centres, gradient_centres, basis):
    """The dense symmetric system matrix, (N, N) float64, in NumPy.

    Layout of the unknowns: alpha (n), beta (m * d, point-major), drift (d + 1).
    """
    from scipy.spatial.distance import cdist

    n, d = centres.shape
    m = 0 if gradient_centres is None else gradient_centres.shape[0]
    size = n + m * d + d + 1
    # Fortran order, so LAPACK can factor it in place (overwrite_a) without a
    # copy; the value block is filled in row slabs of about 32 MiB so that no
    # (n, n) temporary doubles the peak memory.
    a = np.empty((size, size), dtype=np.float64, order="F")
    slab = max(1, (4 * 2**20) // max(n, 1))
    for s in range(0, n, slab):
        e = min(s + slab, n)
        a[s:e, :n] = _np_phi(cdist(centres[s:e], centres), basis)
    drift = slice(n + m * d, size)
    a[:n, drift] = 1.0
    a[:n, n + m * d + 1 :] = centres
    a[drift, drift] = 0.0
    if m:
        gs = slice(n, n + m * d)
        dvg = centres[:, None, :] - gradient_centres[None, :, :]  # (n, m, d)
        rvg = np.sqrt(np.einsum("ijk,ijk->ij", dvg, dvg))
        dvg *= -3.0 * rvg[:, :, None]
        a[:n, gs] = dvg.reshape(n, m * d)
        del dvg
        dgg = gradient_centres[:, None, :] - gradient_centres[None, :, :]
        rgg = np.sqrt(np.einsum("ijk,ijk->ij", dgg, dgg))
        with np.errstate(divide="ignore"):
            inv = np.where(rgg > 0, 1.0 / rgg, 0.0)
        block = a[gs, gs].reshape(m, d, m, d)  # a view: writes land in a
        for i in range(d):
            for j in range(d):
                val = dgg[:, :, i] * dgg[:, :, j] * inv
                if i == j:
                    val += rgg
                block[:, i, :, j] = -3.0 * val
        a[gs, drift] = np.tile(np.hstack([np.zeros((d, 1)), np.eye(d)]), (m, 1))
        a[gs, :n] = a[:n, gs].T
    a[drift, : n + m * d] = a[: n + m * d, drift].T
    return a


def solve_dense(assemble, b, *, what="the RBF system"):
    """Solve the symmetric system, warning and falling back to least squares.

    LAPACK's ``dsysv`` (Bunch-Kaufman LDL^T) factors the matrix in place, so a
    fit holds one matrix; ``dsycon`` then estimates its reciprocal condition
    number. From :data:`ONE_THREAD_FROM` unknowns BLAS is held to one thread
    meanwhile (see :func:`one_blas_thread` for why). ``assemble()`` builds
    the matrix; it is called again for the least-squares fallback.
    """
    import scipy.linalg as sla
    from scipy.linalg import lapack

    a = assemble()
    size = a.shape[0]
    anorm = float(np.abs(a).sum(axis=0).max())
    lwork = int(lapack.dsysv_lwork(size)[0])
    # after scipy.linalg's import, so that its OpenBLAS is among those held
    threads = one_blas_thread() if size >= ONE_THREAD_FROM else contextlib.nullcontext()
    with threads:
        lu, ipiv, x, info = lapack.dsysv(
            a, b, lwork=max(lwork, 1), overwrite_a=True, overwrite_b=False
        )
        rcond = lapack.dsycon(lu, ipiv, anorm)[0] if info == 0 else None
    if info == 0:
        if rcond >= np.finfo(float).eps and np.isfinite(x).all():
            return x
        reason = f"ill-conditioned, reciprocal condition number {rcond:.1e}"
    elif info > 0:
        reason = f"singular: pivot {info} of the LDL^T factorization is zero"
    else:  # pragma: no cover - an argument error is a bug here
        raise RuntimeError(f"dsysv argument {-info} was illegal")
    del a, lu
    warnings.warn(
        f"{what} could not be solved directly ({reason}); falling back to least "
        "squares, so the field may not pass through every point",
        GeomlWarning,
        stacklevel=3,
    )
    a = assemble()
    if not (np.isfinite(a).all() and np.isfinite(b).all()):
        raise ValueError(
            f"{what} is not finite: its points, offsets or gradients are too "
            "large for float64"
        )
    try:
        return sla.lstsq(a, b, check_finite=False)[0]
    except np.linalg.LinAlgError as exc:
        raise ValueError(f"{what} could not be solved: {exc}") from None


def solve_min_norm_drift(assemble, b, drift_basis, *, what="the RBF system"):
    """The minimum-norm solution of a system whose drift block is rank-deficient.

    With the drift matrix ``P`` of rank ``r < d + 1`` the system is singular:
    the drift coefficients ``c`` are fixed only up to the null space of ``P``.
    Writing ``c = V z`` with ``V`` the ``(d + 1, r)`` orthonormal basis of
    ``P``'s row space (``drift_basis``) gives the least-squares solution of
    least norm, which is what ``lstsq`` would return, but from a nonsingular
    system of ``r`` drift unknowns solved like any other (no cut-off on small
    singular values to choose).
    """
    k = len(b) - drift_basis.shape[0]
    r = drift_basis.shape[1]

    def reduced():
        a = assemble()
        out = np.empty((k + r, k + r), dtype=np.float64, order="F")
        out[:k, :k] = a[:k, :k]
        out[:k, k:] = a[:k, k:] @ drift_basis
        out[k:, :k] = out[:k, k:].T
        out[k:, k:] = 0.0
        return out

    z = solve_dense(reduced, np.concatenate([b[:k], drift_basis.T @ b[k:]]), what=what)
    return np.concatenate([z[:k], drift_basis @ z[k:]])
