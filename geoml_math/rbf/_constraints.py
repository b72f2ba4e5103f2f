"""What a HermiteRBF is fitted to: its points, values and normals, as constraints.

Everything the class reads from its arguments before a system is solved: the
normals in their forms (aligned with the points, a (locations, vectors)
pair, derived, none) turned into gradient constraints in the working frame
``(transform(x) - mean) / scale``; the off-surface offset of the thin-plate
and linear bases; exact duplicates merged or refused. Then, for a set of
kept points, the centres and right-hand side of the system (off-surface
points, a rank-deficient drift detected), and the greedy choice of the kept
points under ``max_error``.
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np

from geoml_math._validation import as_float, as_points
from geoml_math._warnings import GeomlWarning

__all__ = [
    "Constraints",
    "as_seed",
    "drift_rank",
    "greedy_selection",
    "merge_duplicates",
    "off_surface_offset",
    "MAX_OFFSET",
]


def as_seed(seed):
    """A numpy Generator from an int, a Generator or None; else a TypeError."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (
        isinstance(seed, numbers.Integral) and not isinstance(seed, bool)
    ):
        return np.random.default_rng(seed)
    raise TypeError(f"seed must be an int, a numpy Generator or None, got {seed!r}")


def _is_pair(normals):
    if isinstance(normals, (tuple, list)) and len(normals) == 2:
        shapes = [np.ndim(part) for part in normals]
        return shapes == [2, 2]
    return False


def _aligned(normals, pts, transform):
    """An (n, d) array of normals, NaN rows for none: (owner, vectors)."""
    n, d = pts.shape
    arr = np.asarray(normals)
    if arr.dtype.kind not in "biuf":  # complex, strings, objects
        raise TypeError(
            f"normals must hold real numbers, got {type(normals).__name__} of "
            f"dtype {arr.dtype}"
        )
    if arr.shape != (n, d):
        raise ValueError(
            f"normals must be aligned with points, ({n}, {d}), or a pair "
            f"(locations, vectors); got shape {arr.shape}"
        )
    arr = arr.astype(np.float64)
    nan = np.isnan(arr)
    part = nan.any(axis=1) & ~nan.all(axis=1)
    if part.any():
        raise ValueError(
            f"normals row {int(np.flatnonzero(part)[0])} is partly NaN: a "
            "row is either a vector or all NaN (no normal there)"
        )
    inf = np.isinf(arr).any(axis=1)
    if inf.any():
        raise ValueError(
            f"normals must be finite where they are not NaN, but row "
            f"{int(np.flatnonzero(inf)[0])} is {arr[np.flatnonzero(inf)[0]].tolist()}"
        )
    owner = np.flatnonzero(~nan.any(axis=1))
    unit = _directions(arr[owner], "normals", rows=owner)
    gloc = pts[owner]
    vectors = transform.covector_in(gloc, unit) if len(owner) else unit
    return owner, vectors


def _directions(vectors, name, rows=None):
    """Finite (m, d) vectors rescaled to unit length; a zero row is a ValueError.

    A normal is a direction: its length would only make the field steeper
    (three times for a vector of length 3), so it is dropped here, in the
    caller's frame. ``rows`` are the row numbers to name (the vectors' own
    indices by default).
    """
    length = _norms(vectors) if len(vectors) else np.zeros(0)
    zero = np.flatnonzero(length == 0.0)
    if zero.size:
        row = int(zero[0] if rows is None else rows[zero[0]])
        raise ValueError(
            f"{name} row {row} has zero length: a normal is a direction, so it "
            "needs one; give NaN for the whole row where a point has no normal"
            if rows is not None
            else f"{name} row {row} has zero length: a normal is a direction, "
            "so it needs one; leave the pair's row out where there is no normal"
        )
    return vectors / length[:, None]


def _gradients(normals, pts, tpts, transform, k):
    """The normals as gradient constraints.

    Returns ``(owner, locations, vectors, transformed_locations)``: ``owner``
    the point index of each gradient row (aligned and derived forms) or None
    (a pair, or none); locations in the caller's frame, vectors and the
    transformed locations in the transformed frame.
    """
    n, d = pts.shape
    if normals is None:
        from geoml_math.geometry import point_normals

        vectors = np.asarray(point_normals(tpts, k=k, orient="concave"), float)
        return np.arange(n), pts, vectors, tpts
    if normals is False:
        return None, np.zeros((0, d)), np.zeros((0, d)), np.zeros((0, d))
    if _is_pair(normals):
        gloc = as_points(normals[0], "normals[0] (locations)", dims=(d,))
        vec = as_points(normals[1], "normals[1] (vectors)", dims=(d,))
        if vec.shape != gloc.shape:
            raise ValueError(
                "normals as a pair needs locations and vectors of one shape, "
                f"got {gloc.shape} and {vec.shape}"
            )
        vec = _directions(vec, "normals[1] (vectors)")
        vectors = transform.covector_in(gloc, vec) if len(gloc) else vec
        tloc = transform.forward(gloc) if len(gloc) else np.zeros((0, d))
        return None, gloc, vectors, tloc
    if normals is True:
        raise TypeError("normals must be an array, a pair, None or False, got True")
    owner, vectors = _aligned(normals, pts, transform)
    return owner, pts[owner], vectors, tpts[owner]


def _norms(v):
    """Row lengths of v, (m,), without overflow or underflow of the squares."""
    big = np.abs(v).max(axis=1)
    safe = np.where(big > 0, big, 1.0)
    return np.linalg.norm(v / safe[:, None], axis=1) * big


def _mean(x):
    """The column means, without the overflow of a sum of huge coordinates."""
    with np.errstate(over="ignore"):
        mean = x.mean(axis=0)
    if np.isfinite(mean).all():
        return mean
    return (x * 0.5**64).mean(axis=0) * 2.0**64


class Constraints:
    """The points, values and gradient constraints of a fit, in the working frame.

    Attributes: ``points`` (n, d) and ``values`` (n,) as given; ``wpts`` the
    points in the working frame ``(transform(x) - mean) / scale``; ``gloc``
    (m, d) the gradient locations in the caller's frame, ``wloc`` and
    ``wgrad`` the locations and gradients in the working frame; ``owner``
    the point each gradient row belongs to (aligned normals), or None for a
    (locations, vectors) pair; ``offset`` the working-frame off-surface
    offset (None until set); ``unique`` the points left once duplicates are
    merged (all until set).
    """

    def __init__(self, pts, values, normals, transform, k):
        tpts = transform.forward(pts)
        owner, gloc, gvec_t, tloc = _gradients(normals, pts, tpts, transform, k)
        mean = _mean(tpts)
        with np.errstate(over="ignore"):
            scale = float(np.ptp(tpts, axis=0).max())
            if scale == 0.0 and len(tloc):
                scale = float(np.ptp(np.vstack([tpts, tloc]), axis=0).max())
        if not np.isfinite(scale):
            raise ValueError(
                "points (transformed, if a transform is given) span more than "
                "float64 holds (a coordinate range "
                "overflows): give them in smaller units, or nearer the origin"
            )
        if scale == 0.0:
            scale = 1.0
        self.mean = mean
        self.scale = scale
        self.points = pts
        self.values = values
        self.wpts = (tpts - mean) / scale
        self.gloc = gloc
        self.wloc = (tloc - mean) / scale
        with np.errstate(over="ignore"):
            self.wgrad = gvec_t * scale  # d/dw = scale * d/dT
        if not np.isfinite(self.wgrad).all():
            raise ValueError(
                "normals times the points' extent overflow float64 (the "
                "field would change by more than 1e308 across the data): "
                "the transform maps the unit normals to covectors too long"
            )
        self.owner = owner
        self.offset = None
        self.unique = np.arange(len(pts))

    def _kept(self, kept):
        """Centres, values and gradient constraints for the points kept."""
        wc = self.wpts[kept]
        vc = self.values[kept]
        if self.owner is None:
            gsel = np.arange(len(self.wloc))
        else:
            keep_mask = np.zeros(len(self.points), dtype=bool)
            keep_mask[kept] = True
            gsel = np.flatnonzero(keep_mask[self.owner])
        wl = self.wloc[gsel]
        wg = self.wgrad[gsel]
        if self.owner is None:
            base = np.zeros(len(gsel))
        else:
            base = self.values[self.owner[gsel]]
        return wc, vc, wl, wg, base, gsel

    def _off_surface(self, wc, vc, wl, wg, base):
        """Value centres and values, each normal as two displaced points."""
        if not len(wl):
            return wc, vc
        mag = _norms(wg)
        ok = mag > 0
        unit = np.zeros_like(wg)
        unit[ok] = wg[ok] / mag[ok, None]
        o = self.offset
        plus = wl[ok] + o * unit[ok]
        minus = wl[ok] - o * unit[ok]
        dv = o * mag[ok]
        centres = np.vstack([wc, plus, minus])
        values = np.concatenate([vc, base[ok] + dv, base[ok] - dv])
        return centres, values

    def system(self, kept, basis):
        """What the system of the points kept is made of.

        Returns ``(centres, values, gradient_centres, gradients, gsel,
        drift_basis)``: gradient centres and gradients None without gradient
        constraints (always for the off-surface bases, whose normals become
        centres), ``gsel`` the gradient rows kept, ``drift_basis`` a (d + 1, r)
        orthonormal basis of the drift's determined directions when the drift
        matrix is rank-deficient (with a warning), else None.
        """
        wc, vc, wl, wg, base, gsel = self._kept(kept)
        d = wc.shape[1]
        if not np.any(vc) and not np.any(wg):
            raise ValueError(
                "all values are zero and there are no (non-zero) normals: the "
                "zero field fits that data, so there is no surface to find; give "
                "normals (or normals=None to derive them), or values that differ"
            )
        if basis != "cubic":
            centres, values = self._off_surface(wc, vc, wl, wg, base)
        elif len(wl):
            return wc, vc, wl, wg, gsel, None
        else:
            centres, values = wc, vc
        # the drift [1, x, ...] is pinned only by centres that span the space
        rank, basis_of_drift = drift_rank(centres)
        if rank == d + 1:
            return centres, values, None, None, gsel, None
        shape = "collinear" if d == 2 else "coplanar"
        where = "line" if d == 2 else "plane"
        if len(centres) == len(vc):  # no off-surface points from normals
            raise ValueError(
                f"the centres are {shape} (drift matrix [1, x, ...] has "
                f"rank {rank} < {d + 1}), so the linear drift is "
                "undetermined and the system singular: with values "
                f"alone nothing says how the field leaves that {where}; "
                f"add points off that {where}, or normals"
            )
        warnings.warn(
            f"the centres and off-surface points are {shape} (drift "
            f"matrix [1, x, ...] has rank {rank} < {d + 1}): the linear "
            "drift across them is undetermined, so the system is "
            "singular; falling back to least squares, the minimum-norm "
            "solution, whose drift has no slope in the directions the "
            "data leave open",
            GeomlWarning,
            stacklevel=4,  # the caller of HermiteRBF._fit, as before the split
        )
        return centres, values, None, None, gsel, basis_of_drift


def drift_rank(centres):
    """The rank of the drift matrix ``[1, x, ...]`` of ``centres`` and an
    orthonormal ``(d + 1, rank)`` basis of the directions it determines.

    One home for the rule (singular values above 1e-10 of the largest entry)
    the class and the partition's patches both apply.
    """
    p = np.hstack([np.ones((len(centres), 1)), centres])
    _, sv, vt = np.linalg.svd(p, full_matrices=False)
    rank = int((sv > 1e-10 * max(1.0, np.abs(p).max())).sum())
    return rank, vt[:rank].T


#: The largest off-surface offset, in extents of the points.
MAX_OFFSET = 1e6


def off_surface_offset(offset, wpts, scale):
    """The off-surface displacement in the working frame.

    ``offset`` in the transformed frame's units, positive and at most
    :data:`MAX_OFFSET` extents, or None for half the median
    nearest-neighbour spacing of the points (0.01 when they have none).
    """
    if offset is not None:
        o = as_float(offset, "offset", positive=True) / scale
        if not o <= MAX_OFFSET:
            raise ValueError(
                f"offset must be at most {MAX_OFFSET:.0e} times the points' "
                f"extent ({scale:.3g}), got {offset!r}: off-surface points "
                "that far out say nothing about the surface"
            )
        return o
    from scipy.spatial import cKDTree

    n = len(wpts)
    if n > 1:
        dist, _ = cKDTree(wpts).query(wpts, k=2)
        spacing = dist[:, 1][dist[:, 1] > 0]
        med = float(np.median(spacing)) if spacing.size else 0.0
    else:
        med = 0.0
    if med == 0.0:
        med = 0.01
    return 0.5 * med


def merge_duplicates(data):
    """The points kept once exact duplicates are merged; refuse conflicting ones.

    Copies of a point (within 1e-12 of the working frame) must carry
    equal values and, where more than one carries a normal, equal
    normals: a NaN normal row is no normal, so it is compatible with any.
    Each group of copies keeps one point, the first with a normal if any
    copy has one (so the normal is kept), else the first. Warns when any is
    merged, attributed (stacklevel) to the line that built the HermiteRBF.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    wpts, vals = data.wpts, data.values
    n = len(wpts)
    unique = np.ones(n, dtype=bool)
    tol = 1e-12
    pairs = cKDTree(wpts).query_pairs(tol, output_type="ndarray")
    if len(pairs):
        vscale = max(float(np.abs(vals).max()), data.scale) * 1e-12
        i, j = pairs.min(axis=1), pairs.max(axis=1)
        # differences of values or gradients near the top of float64 overflow
        # to inf, which compares as a conflict: refused, without the warning
        with np.errstate(over="ignore", invalid="ignore"):
            conflict = np.abs(vals[i] - vals[j]) > vscale
            row = np.full(n, -1)
            if data.owner is not None and len(data.owner):
                row[data.owner] = np.arange(len(data.owner))
                gi, gj = row[i], row[j]
                has = (gi >= 0) & (gj >= 0)  # both carry a normal: compare
                diff = np.zeros(len(i), dtype=bool)
                step = np.abs(data.wgrad[gi[has]] - data.wgrad[gj[has]])
                diff[has] = step.max(axis=1) > 1e-12 * data.scale
                conflict |= diff
        if conflict.any():
            a, b = int(i[conflict][0]), int(j[conflict][0])
            raise ValueError(
                f"points {a} and {b} are duplicates (the same place) with "
                f"different values ({float(vals[a])!r} and {float(vals[b])!r}) "
                "or normals: "
                "no field passes through both, so the system is singular; "
                "remove or average one of them"
            )
        graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
        _, label = connected_components(graph, directed=False)
        # one point per group: the first with a normal, else the first
        key = np.where(row >= 0, 0, 1) * n + np.arange(n)
        order = np.lexsort((key, label))
        first = np.ones(n, dtype=bool)
        first[1:] = label[order[1:]] != label[order[:-1]]
        unique[:] = False
        unique[order[first]] = True
        dropped = np.flatnonzero(~unique)
        warnings.warn(
            f"{len(dropped)} duplicate points (e.g. {int(i[0])} and "
            f"{int(j[0])}) carry equal values and compatible normals; one "
            "copy of each is kept (one with a normal where a copy has one) "
            "and the others are ignored",
            GeomlWarning,
            stacklevel=3,
        )
    return np.flatnonzero(unique)


def greedy_selection(data, max_error, rng, fit, residuals):
    """The points kept under a value budget, and the residuals of their fit.

    Starts from a random subset of ``max(50, n // 10)`` of ``data.unique``
    (plus one point that pins the field, if the subset cannot) and adds the
    ``max(1, n // 10)`` worst points over ``max_error`` each round until none
    is. ``fit(kept)`` fits the points kept; ``residuals()`` then gives the
    value residual of every point.
    """
    n = len(data.points)
    pool = data.unique
    start = min(max(50, n // 10), len(pool))
    step = max(1, n // 10)
    kept = np.sort(rng.choice(pool, size=start, replace=False))
    # the random start must pin the field: add the first point that can
    vk = data.values[kept]
    has_grad = (
        data.owner is None
        and len(data.wloc)
        or (data.owner is not None and np.isin(kept, data.owner).any())
    )
    if not np.any(vk) and not has_grad:
        cand = np.flatnonzero(data.values != 0)
        if data.owner is not None and len(data.owner):
            cand = np.union1d(cand, data.owner)
        cand = np.intersect1d(cand, pool)
        if cand.size:
            kept = np.union1d(kept, cand[:1])
    in_pool = np.zeros(n, dtype=bool)
    in_pool[pool] = True
    while True:
        fit(kept)
        res = residuals()
        over = (np.abs(res) > max_error) & in_pool
        over[kept] = False
        if not over.any():
            return kept, res
        idx = np.flatnonzero(over)
        worst = idx[np.argsort(-np.abs(res[idx]), kind="stable")[:step]]
        kept = np.union1d(kept, worst)
