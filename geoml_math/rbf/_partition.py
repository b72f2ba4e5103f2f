"""A Hermite RBF at deposit scale: a partition of unity over local dense fits.

The dense system of :mod:`geoml_math.rbf._dense` has ``n + m d + d + 1``
unknowns and needs their square in memory: 1e4 points with normals is 12.8
GB. Here the working frame is cut into an octree of cubes, each leaf holding
at most ``patch_size`` scalar constraints (a value is one, a gradient ``d``)
inside its *support*, the leaf's cube enlarged ``overlap`` times about its
centre. Every leaf is fitted with the same dense system (same basis, same
linear drift), in its own frame ``u = (w - c) / h`` (centre ``c``, support
half-width ``h``), so each solve is small and well conditioned; the fits are
independent and run in a process pool, or on Dask when a distributed client
is active (:mod:`geoml_math.rbf._partition_eval` evaluates them).

The field is their Shepard blend, ``F = sum_i w_i f_i / sum_i w_i``, with
``w_i`` the product over the axes of Wendland's C2 function
``psi(t) = (1 - t)^4 (4 t + 1)`` of ``|u_k|``: compactly supported on the
leaf's support and twice continuously differentiable, so ``F`` and its
gradient are continuous across the seams. Every point of a leaf's cube has
``|u_k| <= 1 / overlap < 1`` in its own support, so the supports cover the
root cube with positive weight. A leaf whose support holds too few values
for a fit (inside a body, far from the data) has its support grown to its
``min_values`` nearest value centres. The root cube holds the data, padded by
``pad`` of their extent; a query beyond every support takes the field of the
patch nearest to it (in units of that patch's support), unblended.

Away from the data each patch extrapolates from its own few points, and the
blend of those guesses strays from the one dense fit: on a torus of 2,000
points with normals (data spacing 0.014 of the scale, patches of 1,000
constraints), the largest difference from the dense field is 1e-5 within a
third of a spacing, 9e-4 at 1-2 spacings, 3e-3 at 0.025-0.04 of the scale,
1.3e-2 at 0.04-0.06 and 6e-2 at 0.06-0.1 (overlap 1.6 or patches of 2,000
change that by less than 2x). ``coarse=m`` first fits about ``m`` spread
constraints densely over the whole frame and lets the patches fit what it
leaves (a two-level fit, after Ohtake et al.'s multi-level partition): with
``m = 400`` (349 points kept) those differences become 5e-7, 3e-5, 1e-4,
2e-4 and 4e-4, for 349 more centres at every evaluated point (1e6 points
with a 1e4-point fit: value 2.9 -> 4.2 s CPU, value and gradient 4.9 ->
8.8 s).

References
----------
Ohtake, Y., Belyaev, A., Alexa, M., Turk, G. and Seidel, H.-P. (2003).
Multi-level partition of unity implicits. ACM Transactions on Graphics
22(3), 463-470.

Tobor, I., Reuter, P. and Schlick, C. (2006). Reconstructing multi-scale
variational partition of unity implicit surfaces with attributes. Graphical
Models 68(1), 25-41.

Wendland, H. (2005). Scattered Data Approximation. Cambridge University
Press (chapters 9 and 15: compactly supported functions, partitions of unity).
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

from geoml_math._cores import usable_cores
from geoml_math._validation import as_float, as_int
from geoml_math._warnings import GeomlWarning
from geoml_math.rbf._basis import check_basis
from geoml_math.rbf._constraints import drift_rank
from geoml_math.rbf._dense import (
    assemble,
    one_blas_thread,
    solve_dense,
    solve_min_norm_drift,
)
from geoml_math.rbf._partition_eval import PartitionFit, coarse_field

__all__ = [
    "PartitionFit",
    "dense_bytes",
    "fit_partition",
    "plan_patches",
    "solve_patch",
    "solve_patches",
    "suggested_solver",
    "thin_rows",
]

#: Scalar constraints per patch (its dense system has about this many rows).
DEFAULT_PATCH_SIZE = 1000
#: Support half-width over the leaf cube's half-width.
DEFAULT_OVERLAP = 1.3
# Octree depth cap: a cluster of coincident constraints cannot split forever.
_MAX_DEPTH = 16


def dense_bytes(n_values, n_gradients, d):
    """Bytes of the dense Hermite matrix of ``n_values`` values and gradients."""
    size = n_values + n_gradients * d + d + 1
    return 8.0 * size * size


def _as_locations(centres, values, gradient_centres, gradients):
    c = np.asarray(centres, dtype=np.float64)
    if c.ndim != 2 or c.shape[1] not in (2, 3) or not len(c):
        raise ValueError(f"centres must be (n, 2) or (n, 3), n >= 1, got {c.shape}")
    d = c.shape[1]
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    if v.shape != (len(c),):
        raise ValueError(f"values must be ({len(c)},), got {np.shape(values)}")
    if (gradient_centres is None) != (gradients is None):
        raise ValueError("gradient_centres and gradients go together, or both None")
    if gradient_centres is None:
        g_c, g = np.zeros((0, d)), np.zeros((0, d))
    else:
        g_c = np.asarray(gradient_centres, dtype=np.float64).reshape(-1, d)
        g = np.asarray(gradients, dtype=np.float64).reshape(-1, d)
        if g.shape != g_c.shape:
            raise ValueError(
                f"gradients must match gradient_centres {g_c.shape}, got {g.shape}"
            )
    for name, a in (("centres", c), ("values", v), ("gradients", g)):
        if not np.isfinite(a).all():
            raise ValueError(f"{name} must be finite")
    if not np.isfinite(g_c).all():
        raise ValueError("gradient_centres must be finite")
    return c, v, g_c, g


def _split(loc, cost, root_c, root_h, overlap, patch_size, d):
    """Octree leaves as (centre, half) pairs: supports of at most patch_size."""
    offsets = np.array(np.meshgrid(*[[-1.0, 1.0]] * d, indexing="ij")).reshape(d, -1).T
    leaves = []
    stack = [(root_c, root_h, np.arange(len(loc)), 0)]
    while stack:
        c, h, idx, depth = stack.pop()
        if cost[idx].sum() + d + 1 <= patch_size or depth >= _MAX_DEPTH:
            leaves.append((c, h))
            continue
        sub = loc[idx]
        for off in offsets:
            cc = c + 0.5 * h * off
            inside = np.abs(sub - cc).max(axis=1) <= overlap * 0.5 * h
            stack.append((cc, 0.5 * h, idx[inside], depth + 1))
    centres = np.array([leaf[0] for leaf in leaves])
    halves = np.array([leaf[1] for leaf in leaves])
    return centres, halves


def plan_patches(
    centres,
    gradient_centres,
    *,
    patch_size=DEFAULT_PATCH_SIZE,
    overlap=DEFAULT_OVERLAP,
    min_values=None,
    pad=0.1,
):
    """The patches' cubes: leaf centres, leaf and support half-widths.

    Parameters
    ----------
    centres : (n, d) ndarray
        Value centres, working frame.
    gradient_centres : (m, d) ndarray
        Gradient centres (may be empty).
    patch_size, overlap, min_values, pad
        As in :func:`fit_partition`.

    Returns
    -------
    leaf_centres : (p, d) ndarray
    leaf_halves : (p,) ndarray
        The leaves tile the root cube.
    support_halves : (p,) ndarray
        Half-widths of the supports (Chebyshev radii about the leaf centres),
        at least ``overlap`` times the leaf's.
    """
    from scipy.spatial import cKDTree

    d = centres.shape[1]
    loc = np.vstack([centres, gradient_centres])
    cost = np.concatenate([np.ones(len(centres)), np.full(len(gradient_centres), d)])
    lo, hi = loc.min(axis=0), loc.max(axis=0)
    extent = float((hi - lo).max())
    if extent == 0.0:
        extent = 1.0
    root_h = 0.5 * extent * (1.0 + 2.0 * pad)
    leaf_c, leaf_h = _split(loc, cost, 0.5 * (lo + hi), root_h, overlap, patch_size, d)
    support = overlap * leaf_h
    # leaves whose support holds too few values grow to their nearest ones
    k = min(len(centres), min_values)
    dist, _ = cKDTree(centres).query(leaf_c, k=[k], p=np.inf)
    support = np.maximum(support, dist[:, 0] * (1.0 + 1e-9) + 1e-12 * extent)
    return leaf_c, leaf_h, support


def _drift_basis(centres):
    """An orthonormal basis of the drift's determined directions, or None."""
    rank, basis = drift_rank(centres)
    return None if rank == centres.shape[1] + 1 else basis


def solve_patch(task):
    """One patch's weights from its local system: ``(alpha, beta, drift)``.

    ``task`` is ``(centres, values, gradient_centres, gradients, basis)`` in
    the patch's frame; gradient arrays are None without gradients.
    """
    c, v, g_c, g, basis = task
    d = c.shape[1]
    b = np.concatenate(
        [v, np.zeros(0) if g is None else g.reshape(-1), np.zeros(d + 1)]
    )
    drift_basis = _drift_basis(c) if g_c is None else None
    build = lambda: assemble(c, g_c, basis)  # noqa: E731
    if drift_basis is None:
        x = solve_dense(build, b, what="a partition patch's system")
    else:
        x = solve_min_norm_drift(
            build, b, drift_basis, what="a partition patch's system"
        )
    n = len(c)
    beta = None if g_c is None else x[n : n + g_c.size].reshape(-1, d)
    return x[:n], beta, x[-(d + 1) :]


def solve_patches(tasks):
    """:func:`solve_patch` over a list, BLAS on one thread, warnings counted.

    Returns ``(results, warned)``: the weights and how many patches warned
    (their solve fell back to least squares).
    """
    out, warned = [], 0
    with one_blas_thread(), warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always", GeomlWarning)
        for task in tasks:
            before = len(seen)
            out.append(solve_patch(task))
            warned += len(seen) > before
    return out, warned


def _dask_client():
    """The active distributed Client, or None (distributed is not imported)."""
    if "distributed" not in sys.modules:
        return None
    try:
        from distributed import get_client

        return get_client()
    except (ImportError, ValueError):
        return None


def _run(tasks, n_jobs, use_dask):
    """Every task solved: serially, in a process pool or on Dask."""
    n_chunks = 1 if n_jobs == 1 else min(len(tasks), 4 * n_jobs)
    client = _dask_client() if use_dask in (None, True) else None
    if use_dask is True and client is None:
        raise ValueError("use_dask=True needs an active dask.distributed Client")
    if client is not None:
        n_chunks = min(len(tasks), 4 * max(1, len(client.nthreads())))
    # contiguous chunks of about equal work (cost ~ size^3)
    sizes = np.array([len(t[0]) + (0 if t[2] is None else t[2].size) for t in tasks])
    work = np.cumsum(sizes.astype(float) ** 3)
    cut = np.searchsorted(work, work[-1] * np.arange(1, n_chunks) / n_chunks)
    bounds = np.unique(np.concatenate([[0], cut, [len(tasks)]]))
    chunks = [tasks[s:e] for s, e in zip(bounds[:-1], bounds[1:]) if e > s]
    if client is not None:
        parts = client.gather(client.map(solve_patches, chunks, pure=False))
    elif len(chunks) == 1:
        parts = [solve_patches(chunks[0])]
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
        with ProcessPoolExecutor(max_workers=n_jobs, mp_context=ctx) as pool:
            parts = list(pool.map(solve_patches, chunks))
    results = [r for part, _ in parts for r in part]
    return results, sum(w for _, w in parts)


def thin_rows(x, m):
    """About ``m`` (at most) rows of x spread over its extent, (k,) sorted.

    The first row of each occupied cell of the finest cubic grid over x's
    bounding box that leaves at most ``m`` cells occupied (bisected over the
    cells per axis); all rows when there are at most ``m``.
    """
    if len(x) <= m:
        return np.arange(len(x))
    lo = x.min(axis=0)
    span = float((x.max(axis=0) - lo).max()) or 1.0

    def firsts(cells):
        idx = np.minimum(((x - lo) / span * cells).astype(np.int64), cells - 1)
        key = np.ravel_multi_index(tuple(idx.T), (cells,) * x.shape[1])
        return np.unique(key, return_index=True)[1]

    low, high = 1, 2**20 // 2 ** (x.shape[1] - 1)  # one cell holds at most m
    while low < high:
        mid = (low + high + 1) // 2
        if len(firsts(mid)) <= m:
            low = mid
        else:
            high = mid - 1
    return np.sort(firsts(low))


def _coarse_level(c, v, g_c, g, basis, m):
    """A dense fit of about ``m`` spread constraints, and what it leaves.

    Returns ``(coarse, v_left, g_left)``: the coarse fit as a patch tuple in
    the working frame (None when ``m`` is 0 or its solve warned), and the
    values and gradients minus its field at their centres, which the patches
    then fit. Away from the data the blend of local fits extrapolates each
    from its own few points; the coarse field carries the body's shape there.
    """
    if not m:
        return None, v, g
    vi = thin_rows(c, m)
    same = len(g_c) == len(c) and np.array_equal(g_c, c)
    gi = vi if same else thin_rows(g_c, m) if len(g_c) else np.zeros(0, np.int64)
    task = (
        c[vi],
        v[vi],
        g_c[gi] if len(gi) else None,
        g[gi] if len(gi) else None,
        basis,
    )
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always", GeomlWarning)
        with one_blas_thread():
            alpha, beta, drift = solve_patch(task)
    if any(issubclass(w.category, GeomlWarning) for w in seen):
        return None, v, g
    coarse = (task[0], alpha, task[2], beta, drift, same)
    v_left = v - coarse_field(c, coarse, basis, need_gradient=False)[0]
    g_left = g
    if len(g_c):
        g_left = g - coarse_field(g_c, coarse, basis)[1]
    return coarse, v_left, g_left


# long because the steps (check, plan, gather, solve, store) read as one recipe
def fit_partition(
    centres,
    values,
    gradient_centres=None,
    gradients=None,
    basis="cubic",
    *,
    patch_size=DEFAULT_PATCH_SIZE,
    overlap=DEFAULT_OVERLAP,
    min_values=None,
    pad=0.1,
    n_jobs=None,
    use_dask=None,
    coarse=0,
):
    """A partition-of-unity Hermite fit in the working frame.

    Parameters
    ----------
    centres : (n, d) array_like
        Value centres, in the working frame (of size about 1).
    values : (n,) array_like
    gradient_centres, gradients : (m, d) array_like, optional
        Gradient constraints (cubic basis), or None.
    basis : {"cubic", "thin_plate", "linear"}
        The dense system's basis, as in :func:`geoml_math.rbf._dense.assemble`.
    patch_size : int
        The most scalar constraints a leaf's support may hold before it is
        split (a value counts 1, a gradient d): each dense patch system has
        at most about this many unknowns.
    overlap : float
        Support half-width over the leaf cube's, > 1.
    min_values : int, optional
        The fewest value centres a support holds (grown to reach them), so
        that a patch inside a body or beyond the data still extrapolates
        from enough of them: ``patch_size // (10 (d + 1))`` by default (a
        tenth of a full patch), ``patch_size // 10`` without gradients, and
        at least ``2 (d + 1)``.
    pad : float
        The root cube's margin beyond the data, as a fraction of their extent.
    n_jobs : int, optional
        Processes to fit the patches in; the usable cores by default.
    use_dask : bool, optional
        None: on Dask when a ``dask.distributed`` Client is active; True:
        require one; False: never.
    coarse : int
        About how many value centres (and as many gradient centres) a first,
        dense fit over the whole frame takes, spread over the data
        (:func:`thin_rows`); the patches then fit what it leaves, and the
        field is its field plus their blend. 0 (the default): no coarse
        level. A few hundred cut the blend's error away from the data some
        tenfold (see the module notes), at the cost of that many more
        centres at every evaluated point.

    Returns
    -------
    PartitionFit

    Warns
    -----
    GeomlWarning
        Once, when any patch's solve fell back to least squares.
    """
    basis = check_basis(basis)
    c, v, g_c, g = _as_locations(centres, values, gradient_centres, gradients)
    d = c.shape[1]
    if len(g_c) and basis != "cubic":
        raise ValueError(f"gradient constraints need basis 'cubic', got {basis!r}")
    patch_size = as_int(patch_size, "patch_size", minimum=4 * (d + 1))
    overlap = as_float(overlap, "overlap", positive=True)
    if not overlap > 1.0:
        raise ValueError(f"overlap must be > 1 so the supports overlap, got {overlap}")
    if min_values is None:
        per = patch_size // (10 * (d + 1)) if len(g_c) else patch_size // 10
        min_values = max(2 * (d + 1), per)
    min_values = as_int(min_values, "min_values", minimum=1)
    pad = as_float(pad, "pad", nonnegative=True)
    n_jobs = usable_cores() if n_jobs is None else as_int(n_jobs, "n_jobs", minimum=1)
    coarse = as_int(coarse, "coarse", minimum=0)
    coarse_fit, v, g = _coarse_level(c, v, g_c, g, basis, coarse)
    leaf_c, leaf_h, support = plan_patches(
        c, g_c, patch_size=patch_size, overlap=overlap, min_values=min_values, pad=pad
    )
    from scipy.spatial import cKDTree

    vtree, gtree = cKDTree(c), cKDTree(g_c) if len(g_c) else None
    vin = vtree.query_ball_point(leaf_c, support, p=np.inf, return_sorted=True)
    gin = (
        gtree.query_ball_point(leaf_c, support, p=np.inf, return_sorted=True)
        if gtree is not None
        else [[] for _ in leaf_c]
    )
    tasks, members = [], []
    for i in range(len(leaf_c)):
        vi = np.asarray(vin[i], dtype=np.int64)
        gi = np.asarray(gin[i], dtype=np.int64)
        h = support[i]
        local_c = (c[vi] - leaf_c[i]) / h
        if len(gi):
            task = (local_c, v[vi], (g_c[gi] - leaf_c[i]) / h, g[gi] * h, basis)
        else:
            task = (local_c, v[vi], None, None, basis)
        tasks.append(task)
        members.append((vi, gi))
    results, warned = _run(tasks, n_jobs, use_dask)
    if warned:
        warnings.warn(
            f"{warned} of {len(tasks)} partition patches could not be solved "
            "directly and fell back to least squares, so the field may not "
            "pass through every point there",
            GeomlWarning,
            stacklevel=2,
        )
    patches = []
    for task, (alpha, beta, drift) in zip(tasks, results):
        same = task[2] is not None and np.array_equal(task[2], task[0])
        patches.append((task[0], alpha, task[2], beta, drift, same))
    return PartitionFit(
        leaf_c, leaf_h, support, patches, basis, members=members, coarse=coarse_fit
    )


def suggested_solver(n_values, n_gradients, d, budget):
    """``"dense"`` while the dense matrix fits ``budget`` bytes, else "partition"."""
    return "dense" if dense_bytes(n_values, n_gradients, d) <= budget else "partition"
