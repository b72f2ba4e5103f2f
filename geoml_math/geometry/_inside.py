"""Whether locations fall within a closed body."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Literal, TypeAlias

import numpy as np

from geoml_math._blockwise import (
    PerProcess,
    check_coordinates,
    is_dask_array,
    map_points,
)
from geoml_math._cores import usable_cores
from geoml_math._numeric import DEFAULT_PRECISION, box_spread, frame_scale
from geoml_math._parity import exact_parity
from geoml_math._typing import ArrayLike, BoolArray, MeshLike
from geoml_math._validation import as_int, as_points, check_choice

__all__ = ["inside_solid"]

#: The engine names, for the signature (``METHODS`` is what is checked).
Method: TypeAlias = Literal[
    "auto", "embree", "fast_winding_number", "winding_number", "vtk", "exact_ray"
]

#: Engines ``inside_solid(method=...)`` accepts.
METHODS = (
    "auto",
    "embree",
    "fast_winding_number",
    "winding_number",
    "vtk",
    "exact_ray",
)

#: The default engine where embreex does not import (it has no wheel for
#: Linux on ARM, say): libigl's fast winding number, and its exact one wherever
#: the fast value is farther than ``WINDING_DOUBT`` from a whole number.
FALLBACK = "libigl"

#: Off the surface of a closed body the winding number is a whole number, so
#: a fast (Barnes-Hut, single-precision) value farther than this from one is
#: an approximation error near the surface, and is computed again exactly.
WINDING_DOUBT = 0.1

#: ``method="auto"`` with embree: up to this many locations (in the body's
#: box) per triangle, one call is answered by ``"exact_ray"`` instead, which
#: builds nothing.  Embree's scene costs more to build than to cast into for
#: few locations (embreex copies the arrays in a Python-level loop); the two
#: cost the same at about half a location per triangle, on the
#: 81,920-triangle body of ``bench_inside.py`` and on a 5,120-triangle sphere.
SMALL_QUERY_SHARE = 0.4

#: Query points handed to an engine at a time.
DEFAULT_CHUNK = 2**18

#: ``cross_check=True``: how far from the surface, as a fraction of the
#: mesh's bounding-box diagonal, the two engines may disagree (rounding, and
#: Embree's single precision on the centred coordinates) without an error.
CROSS_CHECK_TOLERANCE = 1e-6

#: The engines see the mesh centred, and scaled by a power of two (exact)
#: when its spread lies outside 2**-40 to 2**40 (1e-12 to 1e12): Embree and
#: libigl's fast winding number work in single precision, whose products
#: overflow beyond about 2**127.
_ENGINE_EXPONENT = 40


def _engine(method, points, triangles):
    """``(queries -> inside, threads)`` for the chosen engine (centred arrays).

    Embree releases the GIL while it casts, so its chunks run on a thread per
    core; libigl threads internally and VTK is left alone.
    """
    if method == "embree":
        from geoml_math.adapters._embree import build_scene, inside_by_rays

        scene = build_scene(points, triangles)

        def cast(q):
            return inside_by_rays(points, triangles, q, scene=scene)

        return cast, usable_cores()
    if method == FALLBACK:
        return lambda q: _inside_by_checked_winding(points, triangles, q), 1
    if method == "exact_ray":
        return lambda q: _inside_by_exact_ray(points, triangles, q), 1
    if method in ("fast_winding_number", "winding_number"):
        from geoml_math.adapters._winding import inside_by_winding

        exact = method == "winding_number"
        return lambda q: inside_by_winding(points, triangles, q, exact=exact), 1
    from geoml_math.adapters._vtk import inside_by_vtk

    return lambda q: inside_by_vtk(points, triangles, q), 1


def _inside_by_checked_winding(points, triangles, queries):
    """Odd rounded winding number: fast, exact where the fast one is doubtful."""
    from geoml_math.adapters._winding import fast_winding_number, winding_number

    w = np.abs(fast_winding_number(points, triangles, queries))
    turns = np.rint(w)
    doubtful = np.flatnonzero(np.abs(w - turns) > WINDING_DOUBT)
    if doubtful.size:
        exact = winding_number(points, triangles, queries[doubtful])
        turns[doubtful] = np.rint(np.abs(exact))
    return np.fmod(turns, 2.0) == 1.0


def _inside_by_exact_ray(points, triangles, queries):
    """Exact parity of one ray each; the checked winding number where the
    triangles are too unevenly sized to bin (``exact_parity`` declines)."""
    odd = exact_parity(points, triangles, queries)
    if odd is None:
        return _inside_by_checked_winding(points, triangles, queries)
    return odd


def default_method() -> str:
    """The engine ``method="auto"`` means here: embree if embreex imports."""
    from geoml_math.adapters._embree import available

    return "embree" if available() else FALLBACK


def inside_solid(
    mesh: MeshLike,
    coordinates: ArrayLike,
    *,
    method: Method = "auto",
    check: bool = False,
    chunk_size: int = DEFAULT_CHUNK,
    cross_check: bool = False,
) -> BoolArray:
    """Whether each location falls within a closed body.

    Parameters
    ----------
    mesh : pyvista.PolyData, trimesh.Trimesh, a read_dxf result or a pair
        The body; a pair is ``(points, triangles)``, ``(v, 3)`` coordinates
        and ``(m, 3)`` vertex indices.  It must be watertight: checking that
        is the caller's business (``open_edges`` tells, or pass
        ``check=True``).  It may be
        wound either way, and may hold several disjoint pieces and cavities
        (a cavity is a closed shell inside the body, wound either way).
    coordinates : (n, 3) array_like or dask.array.Array
        The locations.  A dask array (chunked along the locations) gives a
        lazy dask array back, mapped block by block with the mesh in the
        graph once (needs the ``dask`` extra).
    method : {"auto", "embree", "fast_winding_number", "winding_number", \
"vtk", "exact_ray"}
        The engine.  ``"auto"`` (the default) is ``"embree"``, the fastest of
        the exact ones on many locations, where embreex imports (and
        ``"exact_ray"`` when there are at most ``SMALL_QUERY_SHARE``
        (0.4) locations in the body's box per triangle on the NumPy path,
        where Embree's scene would cost more to build than the casts; the
        two give the same answers off the surface); where it does not (it has no
        wheel for Linux on ARM, Alpine or macOS before 13 on Apple silicon;
        the ``embree`` extra installs it elsewhere) it is
        libigl's fast winding number, computed again exactly wherever the
        fast value lies farther than ``WINDING_DOUBT`` (0.1) from a whole
        number, which gives the same answers off the surface, silently (the
        answer does not change, only the speed: embree is several times
        faster on large queries).  ``"embree"``: ray-crossing parity, robust to rays
        grazing edges and vertices.  ``"exact_ray"``: the parity of one
        ray per location, in a fixed direction tilted off the axes, decided
        with exact orientation signs (a ray through an edge or vertex is
        perturbed symbolically), so exact for every location not within
        rounding (about 1e-16 of the body's size) of the surface; NumPy
        only, nothing to build, fastest for a few thousand locations.
        ``"fast_winding_number"``: libigl's Barnes-Hut winding number,
        approximate near the surface.
        ``"winding_number"``: libigl's exact winding number, O(n m), the
        reference.  ``"vtk"``: VTK's vtkSelectEnclosedPoints (needs the
        ``vtk`` extra, pyvista).
    check : bool
        When True, first ask manifold3d whether the body is a closed manifold,
        and raise ``ValueError`` if not.  The question is put of the mesh
        welded as :func:`open_edges` and :func:`reversed_edges` weld it
        (:func:`weld`'s rule at its default precision, 6 decimal places), so
        a body those call closed and consistently wound passes, however its
        corners are indexed (a triangle soup, copies a few nanometres apart).
        Only the check sees the welded mesh: the engines are given the
        arrays as passed.
    chunk_size : int
        How many locations an engine is given at a time, bounding its
        temporary memory; the answer does not depend on it.
    cross_check : bool
        When True, two independent engines answer: Embree's ray parity and
        libigl's winding number (the fast one, and the exact one wherever the
        two differ).  Where they agree, that is the answer; where they
        disagree within ``CROSS_CHECK_TOLERANCE`` (1e-6) of the bounding-box
        diagonal from the surface, libigl's exact answer is given (either is
        right within rounding there); where they disagree farther from the
        surface, a ``ValueError`` names how many and the first.  Use it
        before a volume or a block model rests on the answer.  ``method`` must
        then be left at ``"auto"``.  It needs embreex (the ``embree`` extra):
        without it there is no second independent engine (libigl's fast
        and exact winding numbers are one method; VTK's is an extra of its
        own and votes over random rays), and an ``ImportError`` says so.
        Combine with ``check=True`` to have manifold3d certify the body
        first.

    Returns
    -------
    inside : (n,) ndarray of bool
        One boolean per location (a lazy dask array for dask locations).

    Raises
    ------
    ImportError
        If ``method="embree"`` or ``cross_check=True`` is asked for where
        embreex does not import (naming ``pip install 'geoml-math[embree]'``),
        or ``method="vtk"`` without pyvista.
    TypeError
        If ``mesh`` is not one of the accepted kinds, or ``check`` is not a bool.
    ValueError
        On a mesh with no triangles, wrong shapes, NaN or infinite values,
        out-of-range indices, an unknown ``method``, (with ``check=True``) a
        body that is not a closed manifold, or (with ``cross_check=True``)
        engines that disagree away from the surface.  Every finite
        coordinate is supported, 1e308 and subnormals included: the engines
        see the body centred on its box and, when its spread lies outside
        1e-12 to 1e12, scaled by a power of two (exact), so their single
        precision neither overflows nor underflows; ``check=True`` welds,
        which refuses spreads too wide for ``precision`` 6.

    See Also
    --------
    open_edges : Whether the body is watertight.
    reversed_edges : Whether its winding is consistent.
    signed_volume : Which way it is wound.

    Notes
    -----
    Inside means an odd number of crossings of the surface on the way out,
    as VTK counts them: the ray engines take the parity of the crossings,
    the winding-number engines test for an odd rounded winding number, which
    is the same thing on a closed surface.  So the engines agree on every
    location not within rounding of the surface, and the answer does not
    depend on which way the body, or any one of its shells, is wound.  Where
    two closed shells overlap (two stope wireframes in one file, say), the
    overlap is crossed twice and reads outside; join such bodies into one
    surface first if their union is meant.

    Locations outside the bounding box of the mesh are outside, decided in
    float64 without asking an engine.  The others, and the mesh, are shifted
    to the centre of that box in float64 before they reach an engine, since
    Embree and libigl's fast winding number work in single precision: at
    mine-grid coordinates (6e6 m) float32 resolves only half a metre, and
    uncentred answers there are wrong within a metre or so of the surface.

    A ray through an edge or vertex, or grazing a face, could count a touch as
    a crossing; such rays are detected from the hit and the location is cast
    again in two more fixed directions, the clean ones deciding.

    References
    ----------
    Jacobson, A., Kavan, L. and Sorkine-Hornung, O. (2013). Robust
    inside-outside segmentation using generalized winding numbers. ACM
    Transactions on Graphics 32(4).

    Barill, G., Dickson, N., Schmidt, R., Levin, D. I. W. and Jacobson, A.
    (2018). Fast winding numbers for soups and clouds. ACM Transactions on
    Graphics 37(4).

    Examples
    --------
    A unit cube, and a location inside, on the far side, and far away:

    >>> pts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...        [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]
    >>> tri = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
    ...        [2, 3, 7], [2, 7, 6], [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]]
    >>> inside_solid((pts, tri), [[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [9, 9, 9]])
    array([ True, False, False])

    Wound inward, the same:

    >>> inward = [t[::-1] for t in tri]
    >>> inside_solid((pts, inward), [[0.5, 0.5, 0.5], [1.5, 0.5, 0.5]])
    array([ True, False])
    """
    from geoml_math.adapters._convert import to_arrays

    points, triangles = to_arrays(mesh, "mesh")
    lazy = is_dask_array(coordinates)
    if lazy:  # shape and dtype now; NaN rows when computed, block by block
        query = check_coordinates(coordinates, "coordinates", (3,))
        if chunk_size is None:  # as the dask path has always taken it
            chunk_size = DEFAULT_CHUNK
    else:
        query = as_points(coordinates, "coordinates")
    engine = check_choice(method, "method", METHODS)
    for name, flag in (("check", check), ("cross_check", cross_check)):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False, got {flag!r}")
    if cross_check and engine != "auto":
        raise ValueError(
            "cross_check=True runs embree and libigl's winding number itself; "
            f"leave method at 'auto' (got {engine!r})"
        )
    chunk_size = as_int(chunk_size, "chunk_size", minimum=1)
    if engine == "embree" or cross_check:  # before any early answer
        from geoml_math.adapters._embree import require_embree

        feature = "inside_solid(cross_check=True)" if cross_check else None
        require_embree(feature or "inside_solid(method='embree')")
    if check:
        _check_closed(points, triangles)
    body: _Body | _CrossCheckedBody
    if cross_check:
        body = _CrossCheckedBody(points, triangles, chunk_size)
    else:
        body = _Body(points, triangles, engine, chunk_size)
    if lazy:
        feature = "inside_solid on a dask array"
        return map_points(_inside_block, query, body, dtype=bool, feature=feature)
    return body.inside(query, once=True)


class _Body(PerProcess):
    """A checked mesh, its box and centre, and its engine built on first use.

    The NumPy path asks it once; on dask it is the payload every block
    shares, so the engine (an Embree scene, say) is built on a process's
    first block and kept for the next.  It pickles without the engine: a
    worker receives the arrays and builds its own.
    """

    def __init__(self, points, triangles, method, chunk_size):
        super().__init__()
        self.points = points
        self.triangles = triangles
        self.auto = method == "auto"
        self.method = default_method() if self.auto else method
        self.chunk_size = chunk_size
        self.lo, self.hi, self.centre, spread = _extent(points, triangles)
        self.scale = frame_scale(spread, _ENGINE_EXPONENT)

    def local(self, xyz):
        """Coordinates as the engine sees them: less the centre, scaled."""
        with np.errstate(over="ignore", invalid="ignore"):
            local = xyz - self.centre
            if self.scale != 1.0:
                local *= self.scale
        # Only vertices no triangle uses lie outside the box and can
        # overflow: they are moved to the centre, where they are harmless.
        if not np.isfinite(local).all():  # (one flat pass when all are)
            local[~np.isfinite(local).all(axis=1)] = 0.0
        return local

    def make(self):
        """``(queries -> inside, threads)``: the engine on the centred mesh."""
        return _engine(self.method, self.local(self.points), self.triangles)

    def inside(self, query, *, once=False):
        """Inside flags of a checked ``(k, 3)`` float64 query.

        ``once``: this is the body's only query (the NumPy path), so with
        ``method="auto"`` a few locations on a large body are answered by
        the vertical rays, which build nothing, rather than by an Embree
        scene made for them alone (``SMALL_QUERY_SHARE``).
        """

        def engine(count):
            if (
                once
                and self.auto
                and self.method == "embree"
                and count <= SMALL_QUERY_SHARE * self.triangles.shape[0]
            ):
                return _engine("exact_ray", self.local(self.points), self.triangles)
            return self.built()

        return _classify(query, self, engine, self.chunk_size)


class _CrossCheckedBody:
    """Embree's ray parity and libigl's winding number on one body.

    Each engine is a :class:`_Body` of its own (so each is built once per
    process and pickles without its engine); their answer where they agree,
    the exact winding number where they do not, and an error where that
    still differs from the rays away from the surface.
    """

    def __init__(self, points, triangles, chunk_size):
        self.rays = _Body(points, triangles, "embree", chunk_size)
        self.winding = _Body(points, triangles, "fast_winding_number", chunk_size)
        # In the engines' units (the diagonal of the centred, scaled box).
        rays = self.rays
        half = (rays.hi * 0.5 - rays.lo * 0.5) * rays.scale
        self.tolerance = CROSS_CHECK_TOLERANCE * 2.0 * float(np.linalg.norm(half))

    def inside(self, query, *, once=False):
        """Inside flags of a checked ``(k, 3)`` float64 query, cross-checked
        (``once`` changes nothing: both engines always answer)."""
        from geoml_math.adapters._distance import point_mesh_distance
        from geoml_math.adapters._winding import inside_by_winding

        rays = self.rays.inside(query)
        answer = self.winding.inside(query)
        disputed = np.flatnonzero(rays != answer)
        if not disputed.size:
            return rays
        body = self.rays
        mesh = body.local(body.points), body.triangles
        centred = body.local(query[disputed])
        answer[disputed] = inside_by_winding(*mesh, centred, exact=True)
        differ = answer[disputed] != rays[disputed]
        disputed, centred = disputed[differ], centred[differ]
        if disputed.size:
            far = disputed[point_mesh_distance(centred, *mesh) > self.tolerance]
            if far.size:
                first = int(far[0])
                raise ValueError(
                    "inside_solid(cross_check=True): embree's ray parity and "
                    "libigl's winding number disagree on "
                    f"{far.size} of {query.shape[0]} queries farther than "
                    f"{self.tolerance / body.scale:.3g} from the surface; the "
                    "first is row "
                    f"{first} at {query[first].tolist()} (embree says "
                    f"{'inside' if rays[first] else 'outside'}). The body is "
                    "probably not closed, or its shells cross: check=True, "
                    "open_edges and reversed_edges say more"
                )
        return answer


def _inside_block(body, block):
    """One dask block's flags: the NumPy checks, then the shared body."""
    return body.inside(as_points(block, "coordinates"))


def _check_closed(points, triangles):
    """Raise ``ValueError`` unless manifold3d calls the welded mesh closed.

    Welded exactly as ``open_edges`` welds (each corner replaced by the first
    point of its welded vertex), so the two agree; manifold3d is handed the
    welded indices and merges nothing itself.  The caller's arrays are not
    changed.
    """
    from geoml_math.adapters._manifold import manifold_status
    from geoml_math.geometry._weld import weld_representatives

    if points.shape[0]:
        triangles = np.take(weld_representatives(points, DEFAULT_PRECISION), triangles)
    closed, status = manifold_status(points, triangles)
    if not closed:
        raise ValueError(
            "mesh is not a closed manifold (manifold3d reports "
            f"{status!r}): some edge is not shared by exactly two triangles "
            "walking it in opposite directions, so inside is not defined; "
            "open_edges and reversed_edges say where"
        )


def _extent(points, triangles):
    """The box of the vertices the triangles use, its centre and spread."""
    used = np.zeros(points.shape[0], dtype=bool)
    used[triangles.reshape(-1)] = True
    corners = points if used.all() else points[used]  # no copy when all are
    # Column by column: NumPy's min(axis=0) of (n, 3) is some 15 times slower.
    lo = np.array([corners[:, j].min() for j in range(corners.shape[1])])
    hi = np.array([corners[:, j].max() for j in range(corners.shape[1])])
    centre, spread = box_spread(np.stack([lo, hi]))  # the box's, from lo and hi
    return lo, hi, centre, spread


def _classify(query, body, get_engine, chunk_size):
    """Inside flags of ``query``: False outside the body's box, the engine's
    answer (on the body's ``local`` coordinates) for the rest.

    ``get_engine(count)`` gives ``(engine, threads)`` for ``count`` rows in
    the box, and is called only when there are some, so a query that misses
    the body builds no engine.
    The candidates go in chunks of at most ``chunk_size``, at least one per
    thread.
    """
    inside = np.zeros(query.shape[0], dtype=bool)
    box = (query >= body.lo) & (query <= body.hi)
    candidates = np.flatnonzero(box.all(axis=1))
    if not candidates.size:
        return inside
    engine, threads = get_engine(candidates.size)
    size = min(chunk_size, -(-candidates.size // threads))
    pieces = [candidates[i : i + size] for i in range(0, candidates.size, size)]

    def run(rows):
        inside[rows] = engine(body.local(query[rows]))

    if threads > 1 and len(pieces) > 1:
        with ThreadPoolExecutor(min(threads, len(pieces))) as pool:
            list(pool.map(run, pieces))
    else:
        for rows in pieces:
            run(rows)
    return inside
