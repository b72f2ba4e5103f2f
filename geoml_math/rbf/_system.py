"""The Hermite RBF system: assembly, solve and evaluation.

Two twins of one system.  ``solve_hermite`` and ``field`` are written in
TensorFlow so that they can sit inside a traced graph and be differentiated
with respect to the centres; ``_assemble`` and ``_solve_dense`` are the NumPy /
LAPACK twin :class:`~geoml_math.rbf.HermiteRBF` fits with, because LAPACK's
symmetric indefinite solver (``?sysv``) has no TensorFlow counterpart.  The
tests check that the two give the same weights.

Kernel, for a value centre ``x`` and a gradient centre ``y``, with
``delta = u - x`` and ``r = |delta|``:

* value basis ``phi(r)``: ``r**3`` (cubic), ``r**2 log r`` (thin_plate) or
  ``r`` (linear);
* gradient basis (cubic only) ``d phi(|u - y|) / dy = -3 r (u - y)``, so that
  ``beta`` is the weight of the derivative with respect to the gradient centre;
* its gradient in ``u``, the Hessian block, ``-3 (delta delta^T / r + r I)``,
  whose limit at ``r = 0`` is ``0``.

The drift is ``[1, x, y(, z)]``; the system is symmetric and indefinite.
"""

from __future__ import annotations

import warnings

import numpy as np
import tensorflow as tf

__all__ = ["solve_hermite", "field", "BASES"]

BASES = ("cubic", "thin_plate", "linear")
_DT = tf.float64


def _check_basis(basis):
    if not isinstance(basis, str) or basis not in BASES:
        listed = ", ".join(repr(b) for b in BASES)
        raise ValueError(f"basis must be one of {listed}, got {basis!r}")
    return basis


# --------------------------------------------------------------------------
# TensorFlow kernels.  Every square root and division is guarded with the
# "double where" so that r = 0 gives finite values and finite gradients.
# --------------------------------------------------------------------------
def _safe(d2):
    """(r, 1/r) from squared distances, both 0 where d2 == 0."""
    pos = d2 > 0
    safe = tf.where(pos, d2, tf.ones_like(d2))
    root = tf.sqrt(safe)
    zero = tf.zeros_like(d2)
    return tf.where(pos, root, zero), tf.where(pos, 1.0 / root, zero), safe, pos


def _phi_and_g(d2, basis):
    """phi(r) and g(r) with grad_u phi(|u - x|) = g(r) (u - x)."""
    r, inv_r, safe, pos = _safe(d2)
    if basis == "cubic":
        return r * d2, 3.0 * r
    if basis == "thin_plate":
        log2 = tf.math.log(safe)  # log r**2, 0 where d2 == 0
        return 0.5 * d2 * log2, tf.where(pos, log2 + 1.0, tf.zeros_like(d2))
    return r, inv_r


def _sq_dist(u, c):
    """Squared distances (q, n), summed one coordinate at a time.

    Explicit differences rather than |u|^2 - 2 u.c + |c|^2: a query on a
    centre gets exactly 0, which the linear kernel needs to reproduce values.
    """
    d = u.shape[-1] if u.shape[-1] is not None else tf.shape(u)[-1]
    total = None
    for a in range(int(d)):
        diff = u[:, a : a + 1] - c[None, :, a]
        total = diff * diff if total is None else total + diff * diff
    return total


def _field(u, centres, alpha, gradient_centres, beta, drift, basis, need_gradient):
    """Value (q,) and, if asked, gradient (q, d) at u; no (q, n, d) temporaries."""
    d2 = _sq_dist(u, centres)
    phi, g = _phi_and_g(d2, basis)
    value = tf.linalg.matvec(phi, alpha) + drift[0] + tf.linalg.matvec(u, drift[1:])
    grad = None
    if need_gradient:
        ga = g * alpha[None, :]
        # sum_i g_i alpha_i (u - x_i)
        grad = u * tf.reduce_sum(ga, axis=1, keepdims=True) - tf.matmul(ga, centres)
        grad = grad + drift[None, 1:]
    if beta is not None:
        if gradient_centres is centres:
            d2y = d2
        else:
            d2y = _sq_dist(u, gradient_centres)
        ry, inv_ry, _, _ = _safe(d2y)
        # beta_j . (u - y_j), as a product: linear in delta, so exact enough.
        bd = (
            tf.matmul(u, beta, transpose_b=True)
            - tf.reduce_sum(gradient_centres * beta, axis=1)[None, :]
        )
        value = value - 3.0 * tf.reduce_sum(ry * bd, axis=1)
        if need_gradient:
            s = bd * inv_ry
            grad = grad - 3.0 * (
                u * tf.reduce_sum(s, axis=1, keepdims=True)
                - tf.matmul(s, gradient_centres)
                + tf.matmul(ry, beta)
            )
    return value, grad


def field(u, centres, alpha, gradient_centres, beta, drift, basis="cubic"):
    """Value and gradient of an interpolant at u, given its weights.

    The functional core :class:`HermiteRBF` evaluates through, exposed for a
    fault network: it runs inside ``tf.function`` and is differentiable with
    respect to every argument.

    Parameters
    ----------
    u : (q, d) float64 tensor
        Where to evaluate, in the frame of the centres.
    centres : (n, d) float64 tensor
        The value centres.
    alpha : (n,) float64 tensor
        Their weights.
    gradient_centres : (m, d) float64 tensor or None
        The gradient centres; None without gradient constraints.
    beta : (m, d) float64 tensor or None
        Their weights, as returned by :func:`solve_hermite`.
    drift : (d + 1,) float64 tensor
        Coefficients of ``[1, x, y(, z)]``.
    basis : {"cubic", "thin_plate", "linear"}
        As in :class:`HermiteRBF`; gradient centres need "cubic".

    Returns
    -------
    value : (q,) float64 tensor
    gradient : (q, d) float64 tensor

    See Also
    --------
    solve_hermite : The weights.

    Examples
    --------
    >>> import tensorflow as tf
    >>> c = tf.constant([[0.0], [1.0], [2.0]], tf.float64)
    >>> a, b, p = solve_hermite(c, tf.constant([0.0, 1.0, 2.0], tf.float64))
    >>> value, grad = field(tf.constant([[0.5]], tf.float64), c, a, None, b, p)
    >>> round(float(value[0]), 12), round(float(grad[0, 0]), 12)
    (0.5, 1.0)
    """
    _check_basis(basis)
    if (gradient_centres is None) != (beta is None):
        raise ValueError(
            "gradient_centres and beta must be given together, or both None"
        )
    if beta is not None and basis != "cubic":
        raise ValueError(
            f"gradient centres need basis 'cubic' (r**3), got {basis!r}: the "
            "thin-plate and linear bases are not twice differentiable at 0"
        )
    u = tf.convert_to_tensor(u, _DT)
    same = gradient_centres is centres
    centres = tf.convert_to_tensor(centres, _DT)
    if gradient_centres is not None:
        gradient_centres = (
            centres if same else tf.convert_to_tensor(gradient_centres, _DT)
        )
        beta = tf.convert_to_tensor(beta, _DT)
    return _field(
        u,
        centres,
        tf.convert_to_tensor(alpha, _DT),
        gradient_centres,
        beta,
        tf.convert_to_tensor(drift, _DT),
        basis,
        True,
    )


def _tf_matrix(centres, gradient_centres, basis):
    """The symmetric system matrix, assembled with TensorFlow."""
    n = tf.shape(centres)[0]
    d = centres.shape[-1]
    one = tf.ones([n, 1], _DT)
    delta = centres[:, None, :] - centres[None, :, :]
    d2 = tf.reduce_sum(delta * delta, axis=-1)
    phi, _ = _phi_and_g(d2, basis)
    p_v = tf.concat([one, centres], axis=1)  # (n, d + 1)
    if gradient_centres is None:
        top = tf.concat([phi, p_v], axis=1)
        k = tf.shape(p_v)[1]
        bottom = tf.concat([tf.transpose(p_v), tf.zeros([k, k], _DT)], axis=1)
        return tf.concat([top, bottom], axis=0)
    m = tf.shape(gradient_centres)[0]
    # value rows against gradient centres: -3 r (x - y)
    dvg = centres[:, None, :] - gradient_centres[None, :, :]
    rvg, _, _, _ = _safe(tf.reduce_sum(dvg * dvg, axis=-1))
    a_vg = tf.reshape(-3.0 * rvg[:, :, None] * dvg, [n, m * d])
    # gradient rows against gradient centres: -3 (dd^T / r + r I)
    dgg = gradient_centres[:, None, :] - gradient_centres[None, :, :]
    rgg, inv_rgg, _, _ = _safe(tf.reduce_sum(dgg * dgg, axis=-1))
    outer = dgg[:, :, :, None] * dgg[:, :, None, :] * inv_rgg[:, :, None, None]
    eye = tf.eye(d, dtype=_DT)[None, None]
    hess = -3.0 * (outer + rgg[:, :, None, None] * eye)  # (m, m, d, d)
    a_gg = tf.reshape(tf.transpose(hess, [0, 2, 1, 3]), [m * d, m * d])
    p_g = tf.tile(
        tf.concat([tf.zeros([d, 1], _DT), tf.eye(d, dtype=_DT)], axis=1), [m, 1]
    )  # (m d, d + 1)
    k = d + 1
    top = tf.concat([phi, a_vg, p_v], axis=1)
    mid = tf.concat([tf.transpose(a_vg), a_gg, p_g], axis=1)
    bottom = tf.concat(
        [tf.transpose(p_v), tf.transpose(p_g), tf.zeros([k, k], _DT)], axis=1
    )
    return tf.concat([top, mid, bottom], axis=0)


def solve_hermite(
    centres, values, gradient_centres=None, gradients=None, basis="cubic"
):
    """The interpolant's weights, as tensors, for centres given as tensors.

    The same symmetric system :class:`HermiteRBF` solves, assembled and solved
    in TensorFlow so that it can sit inside a traced graph and be
    differentiated with respect to the centres. Dense, so for centres in the
    hundreds.

    Parameters
    ----------
    centres : (n, d) float64 tensor
        In the frame the weights will be used in.
    values : (n,) float64 tensor
    gradient_centres, gradients : (m, d) float64 tensors, optional
        Locations and the gradient constraints at them, or None for values
        alone.
    basis : {"cubic", "thin_plate", "linear"}
        As in :class:`HermiteRBF`; gradient constraints need "cubic".

    Returns
    -------
    alpha : (n,) float64 tensor
    beta : (m, d) float64 tensor, or None without gradients
    drift : (d + 1,) float64 tensor
        Coefficients of ``[1, x, y(, z)]``.

    Raises
    ------
    ValueError
        For gradients with a basis other than "cubic", or only one of
        ``gradient_centres`` and ``gradients``.

    See Also
    --------
    field : Evaluate the interpolant.
    HermiteRBF : The same fit with checks, thinning and contouring.

    Notes
    -----
    The matrix is solved by LU with partial pivoting (TensorFlow has no
    symmetric indefinite solver). Run eagerly, a solve that fails or returns
    a non-finite answer warns and falls back to least squares; inside
    ``tf.function`` a non-finite answer falls back the same way, silently.

    Examples
    --------
    >>> import tensorflow as tf
    >>> c = tf.constant([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], tf.float64)
    >>> alpha, beta, drift = solve_hermite(c, tf.constant([0.0, 1.0, 2.0], tf.float64))
    >>> [round(float(v), 12) + 0.0 for v in drift]
    [0.0, 1.0, 2.0]
    """
    _check_basis(basis)
    if (gradient_centres is None) != (gradients is None):
        raise ValueError(
            "gradient_centres and gradients must be given together, or both None"
        )
    if gradients is not None and basis != "cubic":
        raise ValueError(
            f"gradient constraints need basis 'cubic' (r**3), got {basis!r}: the "
            "thin-plate and linear bases are not twice differentiable at 0; "
            "HermiteRBF turns normals into off-surface points for them"
        )
    centres = tf.convert_to_tensor(centres, _DT)
    values = tf.convert_to_tensor(values, _DT)
    if centres.shape.rank != 2 or centres.shape[-1] is None:
        raise ValueError(f"centres must be an (n, d) tensor, got shape {centres.shape}")
    d = int(centres.shape[-1])
    n = tf.shape(centres)[0]
    rhs = [values]
    if gradients is not None:
        gradient_centres = tf.convert_to_tensor(gradient_centres, _DT)
        gradients = tf.convert_to_tensor(gradients, _DT)
        rhs.append(tf.reshape(gradients, [-1]))
    rhs.append(tf.zeros([d + 1], _DT))
    b = tf.concat(rhs, axis=0)[:, None]
    a = _tf_matrix(centres, gradient_centres, basis)
    x = _tf_solve(a, b)[:, 0]
    alpha = x[:n]
    beta = None
    if gradients is not None:
        m = tf.shape(gradient_centres)[0]
        beta = tf.reshape(x[n : n + m * d], [m, d])
    return alpha, beta, x[-(d + 1) :]


def _tf_solve(a, b):
    if tf.executing_eagerly():
        try:
            x = tf.linalg.solve(a, b)
            if bool(tf.reduce_all(tf.math.is_finite(x))):
                return x
            reason = "the solution was not finite"
        except tf.errors.InvalidArgumentError as exc:
            reason = str(exc).splitlines()[0]
        warnings.warn(
            f"solve_hermite: the system could not be solved directly ({reason}); "
            "falling back to least squares. Duplicate centres, or coplanar "
            "centres with a linear drift and no gradients, make it singular.",
            UserWarning,
            stacklevel=3,
        )
        return tf.linalg.pinv(a) @ b
    x = tf.linalg.solve(a, b)
    ok = tf.reduce_all(tf.math.is_finite(x))
    return tf.cond(ok, lambda: x, lambda: tf.linalg.pinv(a) @ b)


# --------------------------------------------------------------------------
# NumPy / LAPACK twin, for HermiteRBF.
# --------------------------------------------------------------------------
def _np_phi(r, basis):
    if basis == "cubic":
        return r * r * r
    if basis == "thin_plate":
        with np.errstate(divide="ignore", invalid="ignore"):
            out = r * r * np.log(r)
        out[r == 0] = 0.0
        return out
    return r


def _assemble(centres, gradient_centres, basis):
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


def _solve_dense(assemble, b, *, what="the RBF system"):
    """Solve the symmetric system, warning and falling back to least squares.

    LAPACK's ``dsysv`` (Bunch-Kaufman LDL^T) factors the matrix in place, so a
    fit holds one matrix; ``dsycon`` then estimates its reciprocal condition
    number. ``assemble()`` builds the matrix; it is called again for the
    least-squares fallback.
    """
    import scipy.linalg as sla
    from scipy.linalg import lapack

    a = assemble()
    size = a.shape[0]
    anorm = float(np.abs(a).sum(axis=0).max())
    lwork = int(lapack.dsysv_lwork(size)[0])
    lu, ipiv, x, info = lapack.dsysv(
        a, b, lwork=max(lwork, 1), overwrite_a=True, overwrite_b=False
    )
    if info == 0:
        rcond, _ = lapack.dsycon(lu, ipiv, anorm)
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
        UserWarning,
        stacklevel=3,
    )
    return sla.lstsq(assemble(), b, check_finite=False)[0]
