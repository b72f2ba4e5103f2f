"""Concave hulls: the Delaunay simplices smaller than a length scale.

The contract (CONVENTIONS.md): SciPy's Delaunay triangulation of the points;
a simplex is kept when its circumradius is strictly below ``length``, flat
simplices counting as infinite; the boundary is every facet of a kept simplex
that faces an unkept simplex or nothing; ``contains`` is "inside a kept
simplex".  The coordinates are centred on their mean before Qhull sees them,
so a small cloud at mine-grid coordinates (7.1e6 m) is triangulated with the
resolution it has near the origin instead of losing its slivers to rounding.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import FLOAT, INDEX
from geoml_math._validation import as_float, as_points

__all__ = ["ConcaveHull", "concave_hull"]

# Facet j of a positively oriented simplex: its vertices other than j, in the
# order that winds the facet outward (counter-clockwise around the kept region
# in 2D, outward normal by the right-hand rule in 3D).
_FACETS = {
    2: np.array([[1, 2], [2, 0], [0, 1]], dtype=INDEX),
    3: np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=INDEX),
}


def _check_spans(centred: np.ndarray, scale: float) -> None:
    """Raise ValueError unless the points span their space.

    ``scale`` is the largest coordinate magnitude before centring: the
    coordinates are only known to ``eps * scale`` each, so singular values
    below about ``sqrt(n) * eps * scale`` are rounding, not spread.
    """
    n, d = centred.shape
    what = {2: "a line", 3: "a plane"}[d]
    if n < d + 1:
        raise ValueError(
            f"points do not span their space: a {d}-D hull needs at least "
            f"{d + 1} points, got {n}, which leaves nothing to triangulate"
        )
    s = np.linalg.svd(centred, compute_uv=False)
    tol = max(n, d) * np.finfo(FLOAT).eps * (s[0] + np.sqrt(n) * scale)
    if not s[-1] > tol:
        raise ValueError(
            f"points do not span their space: all {n} lie on {what} (singular "
            f"values {s.tolist()}), which leaves nothing to triangulate"
        )


def _orient_and_circumradius(centred: np.ndarray, simplices: np.ndarray):
    """Positively oriented simplices and their circumradii (inf when flat)."""
    d = centred.shape[1]
    p0 = centred[simplices[:, 0]]
    edges = [centred[simplices[:, j]] - p0 for j in range(1, d + 1)]
    sq = [np.einsum("ij,ij->i", e, e) for e in edges]
    if d == 2:
        a, b = edges
        det = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        ux = b[:, 1] * sq[0] - a[:, 1] * sq[1]
        uy = a[:, 0] * sq[1] - b[:, 0] * sq[0]
        num = np.hypot(ux, uy)
    else:
        a, b, c = edges
        bc, ca, ab = np.cross(b, c), np.cross(c, a), np.cross(a, b)
        det = np.einsum("ij,ij->i", a, bc)
        u = sq[0][:, None] * bc + sq[1][:, None] * ca + sq[2][:, None] * ab
        num = np.sqrt(np.einsum("ij,ij->i", u, u))
    with np.errstate(divide="ignore", invalid="ignore"):
        radius = num / (2.0 * np.abs(det))
    radius[~(det != 0) | ~np.isfinite(radius)] = np.inf
    oriented = simplices.copy()
    neg = det < 0
    oriented[neg, 0], oriented[neg, 1] = simplices[neg, 1], simplices[neg, 0]
    return oriented, radius, neg


def _barycentric_transforms(centred: np.ndarray, simplices: np.ndarray):
    """SciPy's ``Delaunay.transform``, in closed form and batched.

    ``T[s, :d] @ (x - T[s, d])`` gives the first ``d`` barycentric
    coordinates of ``x`` in simplex ``s``; NaN rows mark flat simplices.
    SciPy computes the same with one LAPACK call per simplex, which under a
    threaded BLAS costs tens of microseconds each.
    """
    d = centred.shape[1]
    v = centred[simplices]  # (m, d + 1, d)
    r = v[:, d]
    cols = [v[:, j] - r for j in range(d)]  # columns of A, A c = x - r
    if d == 2:
        (a, c), (b, e) = cols[0].T, cols[1].T
        det = a * e - b * c
        inv = np.stack([np.stack([e, -b], -1), np.stack([-c, a], -1)], 1)
    else:
        rows = [np.cross(cols[1], cols[2]), np.cross(cols[2], cols[0])]
        rows.append(np.cross(cols[0], cols[1]))
        det = np.einsum("ij,ij->i", cols[0], rows[0])
        inv = np.stack(rows, 1)
    scale = np.prod([np.linalg.norm(c, axis=1) for c in cols], axis=0)
    flat = ~(np.abs(det) > np.finfo(FLOAT).eps * scale)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = inv / det[:, None, None]
    inv[flat] = np.nan
    out = np.empty((len(simplices), d + 1, d), dtype=FLOAT)
    out[:, :d] = inv
    out[:, d] = r
    return out


class ConcaveHull:
    """The alpha shape of a point set: a concave hull at a chosen length.

    The Delaunay triangulation's simplices are kept where their circumradius
    is below ``length``, so the hull follows the data at that scale: it fills
    the interior between drill fences closer than ``length`` apart and leaves
    out a notch wider than that, where a convex hull would bridge the notch
    and a ball around each sample would leave the interior out.  Built by
    `concave_hull`.

    Parameters
    ----------
    points : (n_points, n_dim) array_like
        Sample locations, ``n_dim`` of 2 or 3.
    length : float
        The largest circumradius a kept simplex may have, positive.

    Attributes
    ----------
    points : (n_points, n_dim) ndarray of float64
        The input (a read-only copy).
    length : float
        The circumradius the simplices were kept under.
    kept : (n_simplices,) ndarray of bool
        One boolean per Delaunay simplex.
    simplices : (n_kept, n_dim + 1) ndarray of int64
        The kept simplices, as vertex indices into ``points``, each
        positively oriented (counter-clockwise triangles in 2D, tetrahedra
        of positive volume in 3D).
    boundary : (n_facets, n_dim) ndarray of int64
        The facets of kept simplices that face an unkept one or nothing:
        segments in 2D, triangles in 3D, wound outward (the kept region on
        the left of each segment in 2D, so the outer boundary runs
        counter-clockwise and holes clockwise; outward normals by the
        right-hand rule in 3D).

    Raises
    ------
    ValueError
        If the points do not span their space (fewer than ``n_dim + 1`` of
        them, or all on a line or plane), or Qhull fails on them.

    See Also
    --------
    concave_hull : The same, as a function.
    scipy.spatial.Delaunay : The triangulation the simplices come from.

    Notes
    -----
    The circumradius of a simplex with edge vectors ``e_i = p_i - p_0`` is
    ``|u| / (2 |det E|)`` with ``u`` the closed-form circumcentre numerator,
    so a flat simplex (``det E = 0``) has an infinite circumradius and is
    never kept.  Points Qhull sets aside (exact duplicates) belong to no
    simplex.

    Examples
    --------
    A unit square's two triangles have circumradius 0.707..., so a length of
    1 keeps both and the boundary is the square's four sides:

    >>> hull = ConcaveHull([[0, 0], [1, 0], [1, 1], [0, 1]], 1.0)
    >>> int(hull.kept.sum()), hull.boundary.shape
    (2, (4, 2))
    >>> hull.contains([[0.5, 0.5], [1.5, 0.5]]).tolist()
    [True, False]
    >>> int(ConcaveHull([[0, 0], [1, 0], [1, 1], [0, 1]], 0.5).kept.sum())
    0
    """

    def __init__(self, points, length):
        from scipy.spatial import Delaunay, QhullError

        pts = as_points(points, "points", dims=(2, 3))
        self.length = as_float(length, "length", positive=True)
        self.points = np.array(pts, dtype=FLOAT, copy=True)
        self.points.flags.writeable = False
        self._centre = self.points.mean(axis=0)
        centred = self.points - self._centre
        _check_spans(centred, float(np.abs(self.points).max()))
        try:
            tri = Delaunay(centred)
        except QhullError as exc:
            raise ValueError(
                f"Qhull could not triangulate the {len(centred)} points: {exc}"
            ) from None
        self._delaunay = tri
        d = centred.shape[1]
        raw = tri.simplices.astype(INDEX, copy=False)
        oriented, radius, neg = _orient_and_circumradius(centred, raw)
        self.kept = radius < self.length
        self.simplices = oriented[self.kept]
        # Neighbour j of a simplex lies opposite its vertex j.  Swapping
        # vertices 0 and 1 of a simplex swaps those neighbours too.
        neighbours = tri.neighbors.astype(INDEX, copy=True)
        neighbours[neg, 0], neighbours[neg, 1] = (
            tri.neighbors[neg, 1],
            tri.neighbors[neg, 0],
        )
        kept_nb = neighbours[self.kept]
        facing_out = kept_nb < 0
        facing_out[~facing_out] = ~self.kept[kept_nb[~facing_out]]
        s, j = np.nonzero(facing_out)
        local = _FACETS[d][j]
        self.boundary = np.take_along_axis(self.simplices[s], local, axis=1)

    def contains(self, coordinates):
        """Whether each location lies inside a kept simplex.

        Parameters
        ----------
        coordinates : (n, n_dim) array_like
            Locations, in the same coordinates as ``points``.

        Returns
        -------
        inside : (n,) ndarray of bool
            True where the location falls in a kept simplex.  A location on
            a facet shared by a kept and an unkept simplex may go either way.
        """
        d = self.points.shape[1]
        xyz = as_points(coordinates, "coordinates", dims=(d,))
        tri = self._delaunay
        if getattr(tri, "_transform", 0) is None:
            # Fill SciPy's lazily computed barycentric transforms, which it
            # would otherwise build one LAPACK call per simplex.
            tri._transform = _barycentric_transforms(
                self.points - self._centre, tri.simplices
            )
        found = tri.find_simplex(xyz - self._centre)
        inside = found >= 0
        inside[inside] = self.kept[found[inside]]
        return inside

    def __repr__(self) -> str:
        n, d = self.points.shape
        return (
            f"ConcaveHull({n} points in {d}-D, length={self.length:g}: "
            f"{len(self.simplices)} of {len(self.kept)} simplices kept, "
            f"{len(self.boundary)} boundary facets)"
        )


def concave_hull(points, length):
    """The concave hull of a point set at a length scale: an alpha shape.

    Parameters
    ----------
    points : (n_points, n_dim) array_like
        Sample locations, 2D or 3D.
    length : float
        The largest circumradius a Delaunay simplex may have and still be
        part of the hull: a length in the coordinates' units, so a hull "at
        100 m" spans gaps in the data narrower than that and stops at wider
        ones.

    Returns
    -------
    ConcaveHull
        With ``contains(coordinates)`` for the inside test and ``boundary``
        for the facets.

    Raises
    ------
    ValueError
        If the points do not span their space (fewer than ``n_dim + 1`` of
        them, or all on a line or plane), which leaves nothing to
        triangulate.

    See Also
    --------
    ConcaveHull : The attributes and the inside test.

    Notes
    -----
    A simplex is kept when its circumradius is strictly below ``length``.  A
    length larger than the points' spread keeps every simplex, which is the
    convex hull; the alpha of the alpha-shape literature is ``1 / length``.

    Examples
    --------
    A U of points 1 apart: at length 1 the notch (2 wide) stays open, at
    length 10 it is bridged.

    >>> import numpy as np
    >>> u = [(x, y) for x in range(5) for y in range(5)
    ...      if not (1 < x < 3 and y > 1)]
    >>> concave_hull(u, 1.0).contains([[2.0, 3.5]]).tolist()
    [False]
    >>> concave_hull(u, 10.0).contains([[2.0, 3.5]]).tolist()
    [True]
    """
    return ConcaveHull(points, length)
