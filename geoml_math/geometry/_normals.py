"""Normals of scattered points on a surface (Hoppe et al. 1992).

The contract (CONVENTIONS.md): a point's neighbourhood is the point and its
``k`` nearest neighbours (``k`` clamped to ``n - 1``); its normal is the
direction of least variance there.  With ``orient="concave"`` each connected
piece of the neighbour graph is rooted at the point whose neighbours'
centroid lies furthest off its tangent plane, relative to the median
neighbour distance, and that root's normal is turned toward the centroid;
signs then propagate along a minimum spanning tree of the neighbour graph
weighted ``1 - |n_i . n_j|``.  A piece whose best root reads below 0.02 is
flat, which is warned about.  A vector ``orient`` makes every dot product
with it non-negative.

Everything is batched: one k-d tree query (in the tree's leaf order, so
that neighbours sit near each other in memory), one stacked eigen-solve of
the ``(n, d, d)`` covariances (closed form in 3-D, LAPACK's ``eigh`` where
the closed form cannot separate the eigenvalues), one minimum spanning
tree, one breadth-first walk from a virtual node joined to every root, and
the product of the sign flips along each tree path by pointer doubling
(``log2`` of the tree depth passes).
"""

from __future__ import annotations

import warnings

import numpy as np

from geoml_math._numeric import INDEX, rounding_singular_values, unit_frame
from geoml_math._typing import ArrayLike, FloatArray
from geoml_math._validation import as_int, as_points, as_vector
from geoml_math._warnings import GeomlWarning

__all__ = ["point_normals"]

#: Below this root confidence a piece reads as flat.
FLAT_CONFIDENCE = 0.02
#: The closed-form eigenvectors take cubes of covariances, products of six
#: coordinates: beyond 2**50 (or below 2**-50) they are taken in scaled units.
_SAFE_EXPONENT = 50
# Added to every tree weight so that parallel normals (weight 0) stay edges.
_EDGE_EPS = 1e-9


def _check_spread(centred: np.ndarray, scale: float) -> None:
    """Raise ValueError when the points all coincide, or in 3-D lie on a line.

    ``scale`` is the largest coordinate magnitude before centring: the
    coordinates are only known to ``eps * scale`` each, so singular values
    below about ``sqrt(n) * eps * scale`` are rounding, not spread.
    """
    n, d = centred.shape
    s, tol = rounding_singular_values(centred, scale)
    if not s[0] > tol:
        raise ValueError(
            f"points all coincide ({n} points): there is no surface to take a normal of"
        )
    if d == 3 and not s[1] > tol:
        raise ValueError(
            f"points read as a single line in 3-D ({n} points, singular values "
            f"{s.tolist()}), which cannot fix a normal: give the normals, or "
            "points off the line"
        )


def _smallest_eigenvectors_3x3(cov: np.ndarray) -> np.ndarray:
    """Unit eigenvectors of the smallest eigenvalues of (n, 3, 3) symmetric
    matrices, in closed form; rows it cannot separate go to ``eigh``.

    The eigenvalues come from the trigonometric solution of the
    characteristic cubic (Smith 1961); the eigenvector is the longest cross
    product of two rows of ``C - l_min I``.  Its error is about
    ``eps * l_max / (l_mid - l_min)``, so rows where the two smallest
    eigenvalues are within 1e-6 of the spread (a neighbourhood on a line, or
    no shape at all) are solved by LAPACK instead.
    """
    a00, a11, a22 = cov[:, 0, 0], cov[:, 1, 1], cov[:, 2, 2]
    a01, a02, a12 = cov[:, 0, 1], cov[:, 0, 2], cov[:, 1, 2]
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02
                 + a12 * a12)) / 6.0)  # fmt: skip
    det = (
        b00 * (b11 * b22 - a12 * a12)
        - a01 * (a01 * b22 - a12 * a02)
        + a02 * (a01 * a12 - b11 * a02)
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.clip(det / (2.0 * p**3), -1.0, 1.0)
    r[~np.isfinite(r)] = 0.0
    phi = np.arccos(r) / 3.0
    l_max = q + 2.0 * p * np.cos(phi)
    l_min = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    l_mid = 3.0 * q - l_max - l_min
    m0 = np.stack([a00 - l_min, a01, a02], axis=1)
    m1 = np.stack([a01, a11 - l_min, a12], axis=1)
    m2 = np.stack([a02, a12, a22 - l_min], axis=1)
    cands = np.stack([np.cross(m0, m1), np.cross(m0, m2), np.cross(m1, m2)], 1)
    norms = np.einsum("nij,nij->ni", cands, cands)
    pick = np.argmax(norms, axis=1)
    rows = np.arange(len(cov))
    vec = cands[rows, pick]
    length = np.sqrt(norms[rows, pick])
    hard = ~((l_mid - l_min) > 1e-6 * (l_max - l_min)) | ~(length > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        vec /= length[:, None]
    if hard.any():
        vec[hard] = np.linalg.eigh(cov[hard])[1][:, :, 0]
    return vec


def _least_variance(centred: np.ndarray, neighbours: np.ndarray):
    """Unit normals and the neighbourhood centroids, (n, d) each."""
    hood = centred[neighbours]  # (n, k + 1, d)
    centroid = hood.mean(axis=1)
    hood -= centroid[:, None, :]
    cov = np.matmul(hood.transpose(0, 2, 1), hood)
    if cov.shape[1] == 3:
        return _smallest_eigenvectors_3x3(cov), centroid
    _, vecs = np.linalg.eigh(cov)
    return np.ascontiguousarray(vecs[:, :, 0]), centroid


def _graph(neighbours: np.ndarray, normals: np.ndarray, n: int):
    """The kNN graph weighted 1 - |n_i . n_j| (+ eps), without self loops."""
    from scipy.sparse import csr_matrix

    kk = neighbours.shape[1]
    if np.array_equal(neighbours[:, 0], np.arange(n)):
        # The usual case: each point is its own nearest; the rest is a
        # regular row structure, built without sorting.
        others = neighbours[:, 1:]
        dots = np.einsum("nj,nkj->nk", normals, normals[others]).reshape(-1)
        cols = others.reshape(-1)
        indptr = np.arange(0, n * (kk - 1) + 1, kk - 1, dtype=INDEX)
    else:
        # Duplicate points: drop self loops wherever they fell.
        rows = np.repeat(np.arange(n, dtype=INDEX), kk)
        cols = neighbours.reshape(-1)
        keep = rows != cols
        rows, cols = rows[keep], cols[keep]
        dots = np.einsum("ij,ij->i", normals[rows], normals[cols])
        indptr = np.r_[0, np.cumsum(np.bincount(rows, minlength=n))].astype(INDEX)
    weight = 1.0 - np.abs(dots) + _EDGE_EPS
    return csr_matrix((weight, cols, indptr), shape=(n, n))


def _spanning_forest(graph):
    """The minimum spanning forest, its piece label per point."""
    from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

    tree = minimum_spanning_tree(graph)
    # The forest has the graph's pieces with n - pieces edges: cheap to label.
    _, label = connected_components(tree, directed=False)
    return tree, label


def _roots(label, confidence):
    """The most confident point of each piece (the first on ties)."""
    n_pieces = int(label.max()) + 1
    if n_pieces == 1:
        return np.array([np.argmax(confidence)], dtype=INDEX)
    best = np.full(n_pieces, -np.inf)
    np.maximum.at(best, label, confidence)
    candidate = np.flatnonzero(confidence == best[label])
    _, first = np.unique(label[candidate], return_index=True)
    return candidate[first].astype(INDEX)


def _propagate(tree, normals, roots):
    """Flip normals so signs agree along the minimum spanning forest."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    n = normals.shape[0]
    tree = tree.tocoo()
    # A virtual node n joined to every root makes the forest one tree, so a
    # single breadth-first walk gives every point its parent.
    m = len(roots)
    rows = np.r_[tree.row.astype(INDEX), np.full(m, n, dtype=INDEX)]
    cols = np.r_[tree.col.astype(INDEX), roots.astype(INDEX)]
    data = np.ones(len(rows))
    joined = coo_matrix((data, (rows, cols)), shape=(n + 1, n + 1)).tocsr()
    _, parent = breadth_first_order(joined, n, directed=False, return_predecessors=True)
    parent = parent[:n].astype(INDEX)
    parent[roots] = roots
    # flip[i]: the sign that carries i's normal onto its parent's side.
    flip = np.sign(np.einsum("ij,ij->i", normals, normals[parent]))
    flip[flip == 0] = 1.0
    flip[roots] = 1.0
    # Pointer doubling: flip[i] becomes the product along i's path to the
    # ancestor `up[i]`; when every ancestor is a root, it is the whole path.
    up = parent
    while True:
        nxt = up[up]
        if np.array_equal(nxt, up):
            break
        flip = flip * flip[up]
        up = nxt
    return normals * flip[:, None]


def point_normals(
    points: ArrayLike, k: int = 12, orient: str | ArrayLike = "concave"
) -> FloatArray:
    """Unit normals of a scattered point set lying on a surface.

    Each normal is the direction of least spread among a point's nearest
    neighbours (Hoppe et al. 1992), which fixes it up to sign.  The sign is
    made consistent over the whole set by propagating it along a minimum
    spanning tree of the neighbour graph, from one root per connected piece,
    so that the field can serve as a gradient constraint.

    Parameters
    ----------
    points : (n, d) array_like
        ``d`` of 2 (normals to curves) or 3 (normals to surfaces).
    k : int
        Neighbours per point, at least 1; clamped to ``n - 1``.
    orient : {"concave"} or (d,) array_like
        "concave" (default): the root's normal points toward the side the
        surface curves to, read from where its neighbours' centroid falls
        relative to the tangent plane; the root is the most curved point of
        its piece.  A surface that reads as flat has no such side, which is
        warned about, and the sign is then whatever the root drew.  A vector
        instead orients every normal to have a non-negative component along
        it.

    Returns
    -------
    normals : (n, d) ndarray of float64
        Unit normals.

    Raises
    ------
    ValueError
        In three dimensions, when the points read as a single line, which
        cannot fix a normal: give the normals, or points off the line.  Also
        when all the points coincide, or ``orient`` is neither "concave" nor
        a non-zero ``(d,)`` vector.  Every finite coordinate is supported
        (1e308 and subnormals included): the normals are found in units
        scaled by a power of two, which they do not depend on.

    Warns
    -----
    GeomlWarning
        When some piece's most confident root is below 0.02 with
        ``orient="concave"``: that piece reads as flat and its sign is
        arbitrary.

    See Also
    --------
    concave_hull : The region a point set covers.

    Notes
    -----
    A point's confidence is ``|(c - p) . n| / r``: how far the centroid ``c``
    of its ``k`` neighbours lies off its tangent plane, over the median
    distance ``r`` from the point to them.  On a sphere of radius ``R`` that
    is about ``r / (4 R)``, so a dense sample of a gently curved surface can
    read as flat; a larger ``k`` reads more of the curvature.

    The neighbour graph joins each point to its ``k`` nearest; its pieces
    are its connected components, each oriented from its own root, so two
    bodies far apart are each oriented on their own.  Tree
    weights are ``1 - |n_i . n_j| + 1e-9``, so the sign travels first across
    the edges where the normals agree best.

    With a vector, each normal is flipped on its own so that its dot product
    with the vector is non-negative; no tree is built.  A normal at exactly
    right angles to the vector keeps the sign the eigen-solver gave it.

    References
    ----------
    Hoppe, H., DeRose, T., Duchamp, T., McDonald, J. and Stuetzle, W.
    (1992). Surface reconstruction from unorganized points. SIGGRAPH 1992,
    71-78.

    Examples
    --------
    Eight points on a unit circle: the normals point to the centre.

    >>> import numpy as np
    >>> t = np.arange(8) * np.pi / 4
    >>> xy = np.c_[np.cos(t), np.sin(t)]
    >>> n = point_normals(xy, k=2)
    >>> bool(np.allclose(n, -xy))
    True
    >>> east = point_normals(xy, k=2, orient=[1.0, 0.0])
    >>> bool((east @ [1.0, 0.0] >= 0).all()), bool(np.allclose(east[0], [1, 0]))
    (True, True)
    """
    from scipy.spatial import cKDTree

    pts = as_points(points, "points", dims=(2, 3), min_rows=2)
    n, d = pts.shape
    k = as_int(k, "k", minimum=1)
    if isinstance(orient, str):
        if orient != "concave":
            raise ValueError(
                f"orient must be 'concave' or a ({d},) vector, got {orient!r}"
            )
        direction = None
    else:
        direction = as_vector(orient, "orient", size=d)
        if not np.any(direction):
            raise ValueError(f"orient must be a non-zero vector, got {orient!r}")
        # Only its direction counts: scaled to a largest component of 1, so
        # that no dot product with it overflows (orient=[1e308, 1e308, 0]).
        direction = direction / np.abs(direction).max()

    # In units scaled by a power of two (exact; the normals do not depend on
    # them), so that coordinates of 1e308 or 1e-310 neither overflow nor
    # vanish in the covariances.
    frame, scale, _ = unit_frame(pts, _SAFE_EXPONENT)
    centred = frame - frame.mean(axis=0)
    _check_spread(centred, float(np.abs(pts).max()) * scale)
    k = min(k, n - 1)
    tree = cKDTree(centred)
    # Work in the tree's leaf order: neighbours are then near each other in
    # memory, which halves the cost of every gather below.
    order = tree.indices.astype(INDEX)
    rank = np.empty(n, dtype=INDEX)
    rank[order] = np.arange(n, dtype=INDEX)
    centred = centred[order]
    distance, neighbours = tree.query(centred, k + 1)
    neighbours = rank[neighbours]
    normals, centroid = _least_variance(centred, neighbours)

    if direction is not None:
        dots = normals @ direction
        normals[dots < 0] *= -1.0
        return normals[rank]

    forest, label = _spanning_forest(_graph(neighbours, normals, n))
    # The neighbours' centroid, the point itself left out of it.
    offset = np.einsum("ij,ij->i", centroid - centred, normals) * ((k + 1) / k)
    spacing = np.median(distance[:, 1:], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        confidence = np.abs(offset) / spacing
    confidence[~np.isfinite(confidence)] = 0.0
    roots = _roots(label, confidence)
    normals[roots[offset[roots] < 0]] *= -1.0
    flat = confidence[roots] < FLAT_CONFIDENCE
    if flat.any():
        worst = float(confidence[roots].min())
        warnings.warn(
            f"point_normals: {int(flat.sum())} of {len(roots)} connected "
            f"piece(s) read as flat (best root confidence {worst:.3g} < "
            f"{FLAT_CONFIDENCE}), so their sign is arbitrary; pass a vector "
            "orient to fix it",
            GeomlWarning,
            stacklevel=2,
        )
    return _propagate(forest, normals, roots)[rank]
