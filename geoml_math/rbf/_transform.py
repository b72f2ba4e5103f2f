"""The map a HermiteRBF measures distances in, for anisotropy.

A (d, d) matrix applied as ``x @ M``, or a callable on (n, d) float64 tensors
(TensorFlow differentiates it for the Jacobian), or none: the identity.
"""

from __future__ import annotations

import numpy as np
import tensorflow as tf

__all__ = ["Transform"]

_DT = tf.float64


class Transform:
    """The coordinates' map into the transformed space, and its Jacobian."""

    def __init__(self, transform, d):
        self.matrix = None
        self.func = None
        if transform is None:
            self.matrix = np.eye(d)
            self.identity = True
            return
        self.identity = False
        if callable(transform):
            self.func = transform
            return
        m = np.asarray(transform)
        if m.dtype.kind not in "biuf":  # complex, strings, objects
            raise TypeError(
                "transform must be a (d, d) matrix of real numbers or a callable, "
                f"got {type(transform).__name__} of dtype {m.dtype}"
            )
        if m.shape != (d, d):
            raise ValueError(
                f"transform must be a ({d}, {d}) matrix for {d}-D points, got "
                f"shape {m.shape}"
            )
        m = m.astype(np.float64)
        if not np.isfinite(m).all():
            raise ValueError("transform must be finite")
        size = np.abs(m).max()
        # scale-free: a scaled identity (1e-200 I, 1e200 I) is no flattening
        if size == 0.0 or abs(np.linalg.det(m / size)) <= 1e-12:
            raise ValueError(
                "transform is singular: it flattens space, so distances in it "
                "cannot separate the points"
            )
        self.matrix = m
        self.inv_t = np.linalg.inv(m).T

    def forward(self, x):
        """Transformed coordinates, (n, d) ndarray."""
        if self.func is None:
            return x if self.identity else x @ self.matrix
        y = self.func(tf.constant(x, _DT))
        y = np.asarray(y.numpy() if hasattr(y, "numpy") else y, dtype=np.float64)
        if y.shape != x.shape:
            raise ValueError(
                f"transform must map (n, d) to (n, d), mapped {x.shape} to {y.shape}"
            )
        bad = ~np.isfinite(y).all(axis=1)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"transform must give finite coordinates, but maps row {row} "
                f"{x[row].tolist()} to {y[row].tolist()}"
            )
        return y

    def covector_in(self, x, vectors):
        """Caller-frame gradients at x into the transformed space: J^-T v."""
        if self.func is None:
            return vectors if self.identity else vectors @ self.inv_t
        xt = tf.constant(x, _DT)
        with tf.GradientTape() as tape:
            tape.watch(xt)
            y = self.func(xt)
        jac = tape.batch_jacobian(y, xt).numpy()  # (m, d, d): J[k, i, j] = dy_i/dx_j
        jt = np.transpose(jac, (0, 2, 1))
        return np.linalg.solve(jt, vectors[:, :, None])[:, :, 0]

    def covector_out(self, x, covectors):
        """Transformed-space gradients at x back into the caller's frame: J^T g."""
        if self.func is None:
            return covectors if self.identity else covectors @ self.matrix.T
        xt = tf.constant(x, _DT)
        with tf.GradientTape() as tape:
            tape.watch(xt)
            y = self.func(xt)
        g = tf.constant(covectors, _DT)
        return tape.gradient(y, xt, output_gradients=g).numpy()
