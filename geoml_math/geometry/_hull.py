"""Concave hulls: the Delaunay simplices smaller than a length scale.

The contract (CONVENTIONS.md): SciPy's Delaunay triangulation of the points;
a simplex is kept when its circumradius is strictly below ``length``, flat
simplices counting as infinite; the boundary is every facet of a kept simplex
that faces an unkept simplex or nothing; ``contains`` is "inside a kept
simplex".  The coordinates are centred on their mean before Qhull sees them,
so a small cloud at mine-grid coordinates (7.1e6 m) is triangulated with the
resolution it has near the origin instead of losing its slivers to rounding.

Flat simplices have no thickness, so for the boundary they separate nothing:
on gridded data (drill holes on a collar grid) Qhull fills each face shared
by two cells with one, and counting them as walls would put the grid's every
interior face on the boundary.  A connected flat region is counted as kept
or unkept for the boundary alone, whichever leaves less of it as boundary;
``kept`` and ``contains`` are unchanged (see `ConcaveHull`, Notes).
"""

from __future__ import annotations

import numbers

import numpy as np

from geoml_math._numeric import FLOAT, INDEX, rounding_singular_values, unit_frame
from geoml_math._typing import ArrayLike, BoolArray
from geoml_math._validation import as_float, as_points

__all__ = ["ConcaveHull", "concave_hull"]

# Facet j of a positively oriented simplex: its vertices other than j, in the
# order that winds the facet outward (counter-clockwise around the kept region
# in 2D, outward normal by the right-hand rule in 3D).
_FACETS = {
    2: np.array([[1, 2], [2, 0], [0, 1]], dtype=INDEX),
    3: np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=INDEX),
}


# A simplex is flat when one of its vertices lies within this many units of
# rounding (eps times the coordinates' magnitude) of the opposite facet: its
# volume is then zero to the precision the coordinates are known to.  Qhull's
# triangulated output on gridded data holds such simplices, exactly flat on
# an axis-aligned grid and flat to within about one unit once rotated.  So
# is one whose vertices all lie within as much of one line (3-D; of one
# point in 2-D): its facets are themselves flat, its height rounding.
_FLAT_ULPS = 16.0


#: Circumradii take products of up to five coordinates: beyond 2**50 (or
#: below 2**-50) they and Qhull work in scaled units.
_SAFE_EXPONENT = 50


def _check_length(length: object) -> float:
    """``length`` as a float: positive, or +inf for the convex hull."""
    if isinstance(length, numbers.Real) and not isinstance(length, bool):
        x = float(length)
        if np.isnan(x):
            raise ValueError(f"length must be a positive number, got {x}")
        if not x > 0:
            raise ValueError(
                f"length must be positive (or inf for the convex hull), got {x}"
            )
        if x == np.inf:
            return x
    return as_float(length, "length", positive=True)


def _check_count(points: np.ndarray) -> None:
    """Raise ValueError if there are too few points for one simplex."""
    n, d = points.shape
    if n < d + 1:
        raise ValueError(
            f"points do not span their space: a {d}-D hull needs at least "
            f"{d + 1} points, got {n} (points of shape {points.shape}), which "
            "leaves nothing to triangulate"
        )


def _check_spans(centred: np.ndarray, scale: float) -> None:
    """Raise ValueError unless the points span their space.

    ``scale`` is the largest coordinate magnitude before centring: the
    coordinates are only known to ``eps * scale`` each, so singular values
    below about ``sqrt(n) * eps * scale`` are rounding, not spread.
    """
    n, d = centred.shape
    what = {2: "a line", 3: "a plane"}[d]
    s, tol = rounding_singular_values(centred, scale)
    if not s[-1] > tol:
        raise ValueError(
            f"points do not span their space: all {n} lie on {what} (singular "
            f"values {s.tolist()}), which leaves nothing to triangulate"
        )


def _cross(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Cross products of 3-vectors stored as rows, ``(3, m)``: NumPy's
    ``cross`` term for term, without its axis shuffling (and, written in
    place, in a tenth of the time of the same as whole expressions)."""
    out = np.empty_like(p)
    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        np.multiply(p[i], q[j], out=out[k])
        out[k] -= p[j] * q[i]
    return out


def _orient_and_circumradius(centred: np.ndarray, simplices: np.ndarray, tol):
    """Positively oriented simplices, their circumradii and which are flat.

    A simplex is flat when its smallest height, ``|det E|`` over its largest
    facet, is at most ``tol``, or when that facet is itself flat to ``tol``
    (its doubled size at most ``2 tol`` times the longest edge in 3-D; the
    longest edge at most ``2 tol`` in 2-D), since the height is then rounding
    over rounding; flat simplices get an infinite radius.
    """
    d = centred.shape[1]
    # One gather into rows (coordinate k of vertex j of every simplex, each
    # row contiguous), so that everything below is arithmetic on whole rows:
    # a third of the time of per-vertex gathers of (m, d) blocks.
    g = np.take(centred.T.copy(), simplices.T, axis=1)  # (d, d + 1, m)
    e = g[:, 1:] - g[:, :1]  # e[k, j]: coordinate k of edge j, from vertex 0
    # Dot products of 3-vectors are summed (x + z) + y, the order NumPy's
    # einsum took for them before, so the radii (and what is kept) stay.
    sq = e[0] * e[0]
    if d == 3:
        sq += e[2] * e[2]
    sq += e[1] * e[1]
    if d == 2:
        (ax, bx), (ay, by) = e
        det = ax * by - ay * bx
        ux = by * sq[0] - ay * sq[1]
        uy = ax * sq[1] - bx * sq[0]
        num = np.hypot(ux, uy)
    else:
        a, b, c = e[:, 0], e[:, 1], e[:, 2]
        bc, ca, ab = _cross(b, c), _cross(c, a), _cross(a, b)
        det = a[0] * bc[0]
        det += a[2] * bc[2]
        det += a[1] * bc[1]
        u = sq[0] * bc
        u += sq[1] * ca
        u += sq[2] * ab
        num = u[0] * u[0]
        num += u[2] * u[2]
        num += u[1] * u[1]
        np.sqrt(num, out=num)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        radius = num / (2.0 * np.abs(det))
    # Every edge is at most twice the longest from vertex 0, so a facet's
    # (squared) size is at most 4 M in 2-D and 16 M^2 in 3-D, its area
    # doubled: a cheap first test, exact sizes only for the few it leaves.
    longest = np.maximum(sq[0], sq[1])
    if d == 3:
        np.maximum(longest, sq[2], out=longest)
        longest *= longest
    det2 = det * det
    flat = ~(det2 > (tol * tol * (4.0 if d == 2 else 16.0)) * longest)
    maybe = np.flatnonzero(flat)
    if len(maybe):
        v = centred[simplices[maybe]]
        facets = v[:, _FACETS[d]]  # (k, d + 1, d, d)
        if d == 2:
            size = facets[:, :, 1] - facets[:, :, 0]
        else:
            size = np.cross(
                facets[:, :, 1] - facets[:, :, 0], facets[:, :, 2] - facets[:, :, 0]
            )
        largest = np.einsum("ijk,ijk->ij", size, size).max(axis=1)
        low = ~(det2[maybe] > tol * tol * largest)
        # A simplex whose facets are all within rounding of flat has a height
        # that is rounding over rounding, of any size: it is flat too.  In
        # 3-D these are "needles", four vertices along one line of a rotated
        # grid: every facet's doubled area is at most 2 ``tol`` times the
        # longest edge (every vertex within about ``tol`` of that edge's
        # line).  In 2-D, the three vertices within ``tol`` of one another:
        # the longest edge at most 2 ``tol``.  Either way ``det2`` is below
        # the cheap bound, so such simplices are among the candidates here.
        if d == 2:
            low |= ~(largest > 4.0 * tol * tol)
        else:
            ends = v[:, [0, 0, 0, 1, 1, 2]] - v[:, [1, 2, 3, 2, 3, 3]]
            edge2 = np.einsum("ijk,ijk->ij", ends, ends).max(axis=1)
            low |= ~(largest > 4.0 * tol * tol * edge2)
        flat[maybe] = low
    flat |= ~np.isfinite(radius)
    radius[flat] = np.inf
    neg = det < 0
    oriented = simplices.copy()
    oriented[:, 0] = np.where(neg, simplices[:, 1], simplices[:, 0])
    oriented[:, 1] = np.where(neg, simplices[:, 0], simplices[:, 1])
    return oriented, radius, neg, flat


def _facet_sizes(centred: np.ndarray, facets: np.ndarray) -> np.ndarray:
    """Lengths (2-D) or areas (3-D) of facets given as vertex indices."""
    v = centred[facets]
    if facets.shape[1] == 2:
        return np.linalg.norm(v[:, 1] - v[:, 0], axis=1)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    return 0.5 * np.sqrt(np.einsum("ij,ij->i", n, n))


def _filled_flats(centred, oriented, neighbours, kept, flat):
    """Which flat simplices the boundary treats as kept.

    Flat simplices sharing a facet form a flat region with no thickness
    (coplanar in 3-D, collinear in 2-D, when the points are exact).  The
    non-flat simplices on either side of a region each cover it once with
    their facets.  Counting the region as kept or as unkept both leave a
    boundary that is closed and encloses the kept volume; the region is
    counted as kept when the kept simplices facing it cover more of it than
    the unkept ones do, which is exact when either side is all kept or all
    unkept (so always at a length beyond the spread) and otherwise leaves the
    smaller area of internal facets (see `ConcaveHull`).  A region that
    faces nothing lies on the convex hull and is never counted as kept.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    d = centred.shape[1]
    which = np.flatnonzero(flat)
    nb = neighbours[which]
    local = np.full(len(flat), -1, dtype=INDEX)
    local[which] = np.arange(len(which), dtype=INDEX)
    # Components of the flat simplices, adjacent across a shared facet.
    inner = nb >= 0
    inner[inner] = flat[nb[inner]]
    r, c = np.nonzero(inner)
    graph = coo_matrix(
        (np.ones(len(r), dtype=np.int8), (r, local[nb[r, c]])),
        shape=(len(which), len(which)),
    )
    count, label = connected_components(graph, directed=False)
    # The external facets of each component, and what lies beyond them.
    r, c = np.nonzero(~inner)
    beyond = nb[r, c]
    facets = np.take_along_axis(oriented[which[r]], _FACETS[d][c], axis=1)
    size = _facet_sizes(centred, facets)
    void = beyond < 0
    kept_beyond = ~void
    kept_beyond[kept_beyond] = kept[beyond[kept_beyond]]
    comp = label[r]
    kept_size = np.bincount(comp, weights=size * kept_beyond, minlength=count)
    other_size = np.bincount(comp, weights=size * ~kept_beyond, minlength=count)
    faces_void = np.bincount(comp, weights=void, minlength=count) > 0
    # The margin keeps a region covered by kept facets on one side and
    # unkept on the other (a tie) unkept, whichever way rounding goes.
    fill = ~faces_void & (other_size < (1.0 - 1e-9) * kept_size)
    return fill[label]


def _boundary(centred, oriented, neighbours, kept, flat):
    """The boundary facets, wound outward (see `ConcaveHull`)."""
    d = centred.shape[1]
    filled = np.zeros(len(kept), dtype=bool)
    if flat.any():
        filled[flat] = _filled_flats(centred, oriented, neighbours, kept, flat)
    solid = kept | filled if filled.any() else kept
    # Facets of kept simplices facing nothing, or neither a kept simplex
    # nor a flat region counted as kept.
    rows = np.flatnonzero(kept)
    kept_nb = neighbours[rows]
    facing_out = ~solid[kept_nb]  # nothing (-1) reads a wrong entry: ...
    facing_out |= kept_nb < 0  # ... overruled here
    s, j = np.nonzero(facing_out)
    out = oriented[rows[s, None], _FACETS[d][j]]
    if not filled.any():
        return out
    # Across a flat region counted as kept, the kept simplices beyond it
    # meet the unkept simplices on this side: their facets facing the region
    # are boundary, wound into them (outward from the kept region).
    open_ = ~kept & ~flat
    open_nb = neighbours[open_]
    facing_in = open_nb >= 0
    facing_in[facing_in] = filled[open_nb[facing_in]]
    s, j = np.nonzero(facing_in)
    inward = np.take_along_axis(oriented[open_][s], _FACETS[d][j][:, ::-1], axis=1)
    return np.concatenate([out, inward])


def _barycentric_transforms(centred: np.ndarray, simplices: np.ndarray):
    """SciPy's ``Delaunay.transform``, in closed form and batched.

    ``T[s, :d] @ (x - T[s, d])`` gives the first ``d`` barycentric
    coordinates of ``x`` in simplex ``s``; NaN rows mark flat simplices.
    SciPy computes the same with one LAPACK call per simplex, which under a
    threaded BLAS costs tens of microseconds each.
    """
    d = centred.shape[1]
    # Rows of coordinates, as in `_orient_and_circumradius`: the same
    # arithmetic as on (m, d) blocks, term for term, in a third of the time.
    g = np.take(centred.T.copy(), simplices.T, axis=1)  # (d, d + 1, m)
    r = g[:, d]
    cols = g[:, :d] - r[:, None]  # cols[k, j]: coordinate k of column j of A
    if d == 2:
        (a, b), (c, e) = cols
        det = a * e - b * c
        inv = np.stack([np.stack([e, -b]), np.stack([-c, a])])
    else:
        c0, c1, c2 = cols[:, 0], cols[:, 1], cols[:, 2]
        inv = np.stack([_cross(c1, c2), _cross(c2, c0), _cross(c0, c1)])
        det = cols[0, 0] * inv[0, 0]
        det += cols[2, 0] * inv[0, 2]
        det += cols[1, 0] * inv[0, 1]
    # Column lengths summed x + y (+ z), as ``np.linalg.norm`` does.
    norms = cols[0] * cols[0]
    for k in range(1, d):
        norms += cols[k] * cols[k]
    np.sqrt(norms, out=norms)
    scale = norms[0]
    for j in range(1, d):
        scale = scale * norms[j]
    flat = ~(np.abs(det) > np.finfo(FLOAT).eps * scale)
    out = np.empty((len(simplices), d + 1, d), dtype=FLOAT)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(inv, det, out=out[:, :d].transpose(1, 2, 0))
    out[flat, :d] = np.nan
    out[:, d] = r.T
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
        The largest circumradius a kept simplex may have, positive; ``inf``
        keeps every simplex that is not flat, which is the convex hull.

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
        The facets of kept simplices that face an unkept one or nothing,
        flat simplices counting as no thickness between the two (Notes):
        segments in 2D, triangles in 3D, wound outward (the kept region on
        the left of each segment in 2D, so the outer boundary runs
        counter-clockwise and holes clockwise; outward normals by the
        right-hand rule in 3D).  Closed, and enclosing the volume (area in
        2D) of the kept simplices.

    Raises
    ------
    ValueError
        If the points do not span their space (fewer than ``n_dim + 1`` of
        them, or all on a line or plane, within rounding), or Qhull fails on
        them; if ``length`` is NaN, zero or negative.  Every finite
        coordinate is supported, 1e308 and subnormals included: Qhull and the
        circumradii work in units scaled by a power of two (exact), and
        ``contains`` reads a location beyond float64's reach from the points
        (its difference from them overflows) as outside.
    TypeError
        If ``length`` is not a real number.

    See Also
    --------
    concave_hull : The same, as a function.
    scipy.spatial.Delaunay : The triangulation the simplices come from.

    Notes
    -----
    The circumradius of a simplex with edge vectors ``e_i = p_i - p_0`` is
    ``|u| / (2 |det E|)`` with ``u`` the closed-form circumcentre numerator.
    A simplex is flat when one of its vertices lies within rounding of the
    opposite facet: 16 ``eps`` times the coordinates' magnitude (the largest
    before centring plus the largest after), about 3e-8 m at 7.1e6 m; or when
    all its vertices lie within about that of one line in 3-D (its largest
    facet is itself flat: a "needle" along a rotated grid line, whose height
    is rounding over rounding), or of one point in 2-D.  A flat simplex has
    an infinite circumradius and is never kept, whatever ``length``.  Points
    Qhull sets aside (exact duplicates) belong to no simplex.

    Qhull's triangulation of gridded points holds flat simplices: where the
    cells either side of a grid face split it along different diagonals, a
    simplex of the face's four coplanar corners fills the mismatch (exactly
    flat on an axis-aligned grid, to rounding on a rotated one).  They have
    no volume, so ``contains`` is unaffected; for the boundary they have no
    thickness either.  The flat simplices that share facets form connected
    flat regions, each covered once by the facets of the simplices on either
    side.  A region is counted as kept, for the boundary only, when the kept
    simplices facing it cover more of it than the unkept ones, and nothing
    faces it (a region on the convex hull never is).  The boundary is then
    the facets of kept simplices facing an unkept simplex, nothing, or a
    flat region counted as unkept; and, across a flat region counted as
    kept, the facets of the unkept simplices facing it, wound into them:
    those are where the kept simplices beyond the region meet the unkept
    ones.  Either way the boundary is that of a set of whole simplices, so
    it is closed and encloses the kept volume.  It is exact when the
    simplices on one side of each flat region are all kept or all unkept,
    which includes every flat region at a length beyond the points' spread
    (the boundary is then the convex hull's) and, on a complete rectilinear
    grid, every length (each side of a face is one cell, whose simplices
    share a circumsphere).  Where both sides are part kept, part unkept, the
    true boundary cuts the region's facets and is no union of Delaunay
    facets: the boundary then also holds a double layer of facets, wound
    both ways, where both sides are kept (region counted as unkept) or both
    unkept (counted as kept), whichever is smaller.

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

    A 3 x 3 x 3 grid: its flat simplices are not kept, but they are no
    walls, so at an infinite length the boundary is the cube's six faces,
    each of four squares in two triangles:

    >>> import numpy as np
    >>> grid = np.stack(np.meshgrid(*[range(3)] * 3), -1).reshape(-1, 3)
    >>> hull = ConcaveHull(grid, np.inf)
    >>> bool(hull.kept.all()), len(hull.boundary)
    (False, 48)
    """

    def __init__(self, points: ArrayLike, length: float) -> None:
        from scipy.spatial import Delaunay, QhullError

        pts = as_points(points, "points", dims=(2, 3))
        _check_count(pts)
        self.length = _check_length(length)
        self.points = np.array(pts, dtype=FLOAT, copy=True)
        self.points.flags.writeable = False
        # Qhull and the circumradii work in units scaled by a power of two
        # (exact), so that coordinates of 1e308 or 1e-310 neither overflow
        # nor vanish: ``_local`` maps coordinates there.
        _, self._scale, self._origin = unit_frame(self.points, _SAFE_EXPONENT)
        centred = self._local(self.points, centre=False)
        self._centre = centred.mean(axis=0)
        centred -= self._centre
        magnitude = float(np.abs(self.points).max()) * self._scale
        _check_spans(centred, magnitude)
        try:
            tri = Delaunay(centred)
        except QhullError as exc:
            raise ValueError(
                f"Qhull could not triangulate the {len(centred)} points: {exc}"
            ) from None
        self._delaunay = tri
        raw = tri.simplices.astype(INDEX, copy=False)
        if raw.size and int(raw.max()) >= len(centred):
            # Qhull's point at infinity (option Qz) left in a simplex: it
            # happens on points within rounding of a plane (a line in 2-D).
            raise ValueError(
                f"Qhull could not triangulate the {len(centred)} points: they "
                "lie within rounding of a plane (a line in 2-D), and its "
                "triangulation holds a point that is not one of them"
            )
        # Centred coordinates carry the rounding of the originals, and of
        # the subtraction: heights within a few units of it are no heights.
        unit = np.finfo(FLOAT).eps * (magnitude + float(np.abs(centred).max()))
        oriented, radius, neg, flat = _orient_and_circumradius(
            centred, raw, _FLAT_ULPS * unit
        )
        self.kept = radius < self.length * self._scale
        self.simplices = oriented[self.kept]
        # Neighbour j of a simplex lies opposite its vertex j.  Swapping
        # vertices 0 and 1 of a simplex swaps those neighbours too.
        nb = tri.neighbors
        neighbours = nb.astype(INDEX, copy=True)
        neighbours[:, 0] = np.where(neg, nb[:, 1], nb[:, 0])
        neighbours[:, 1] = np.where(neg, nb[:, 0], nb[:, 1])
        self.boundary = _boundary(centred, oriented, neighbours, self.kept, flat)

    def contains(self, coordinates: ArrayLike) -> BoolArray:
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
                self._local(self.points), tri.simplices
            )
        local = self._local(xyz)
        finite = np.isfinite(local).all(axis=1)  # beyond float64 is outside
        local[~finite] = 0.0
        found = np.where(finite, tri.find_simplex(local), -1)
        inside = found >= 0
        inside[inside] = self.kept[found[inside]]
        return inside

    def _local(self, xyz: np.ndarray, *, centre: bool = True) -> np.ndarray:
        """Coordinates in the hull's own frame (a new array): those of
        ``unit_frame``, less the points' mean there when ``centre``."""
        with np.errstate(over="ignore", invalid="ignore"):
            local = (xyz - self._origin) * self._scale
        if centre:
            local -= self._centre
        return local

    def __repr__(self) -> str:
        n, d = self.points.shape
        return (
            f"ConcaveHull({n} points in {d}-D, length={self.length:g}: "
            f"{len(self.simplices)} of {len(self.kept)} simplices kept, "
            f"{len(self.boundary)} boundary facets)"
        )


def concave_hull(points: ArrayLike, length: float) -> ConcaveHull:
    """The concave hull of a point set at a length scale: an alpha shape.

    Parameters
    ----------
    points : (n_points, n_dim) array_like
        Sample locations, 2D or 3D.
    length : float
        The largest circumradius a Delaunay simplex may have and still be
        part of the hull: a length in the coordinates' units, so a hull "at
        100 m" spans gaps in the data narrower than that and stops at wider
        ones.  Positive; ``inf`` asks for the convex hull.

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
        triangulate; if Qhull fails on them; if ``length`` is NaN, zero or
        negative.
    TypeError
        If ``length`` is not a real number.

    See Also
    --------
    ConcaveHull : The attributes and the inside test.

    Notes
    -----
    A simplex is kept when its circumradius is strictly below ``length``,
    flat simplices never.  A length larger than the points' spread keeps
    every simplex but the flat ones, which is the convex hull: flat
    simplices have no volume and are no walls for the boundary, which is
    the convex hull's surface (see `ConcaveHull`, Notes).  The alpha of the
    alpha-shape literature is ``1 / length``.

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
